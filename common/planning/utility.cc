#include "common/planning/utility.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include <Eigen/Cholesky>

#include "common/models/bearing.h"
#include "common/models/rssi.h"
#include "common/planning/utility_kernel.h"

namespace meshsense::planning {

namespace {

using detail::BestFilter;
using detail::FilterArgs;
using detail::kLanes;
using detail::StateSize;

constexpr int kMaxNodes = kMaxVehicles + 1;
static_assert(kMaxNodes <= models::RouteSolver::kMaxNodes);

// Hops from node n to the base following next hops (-1 when unreachable).
int HopsFromVia(const models::RouteSolver::Result& r, int n) {
  int hops = 0;
  for (int cur = n; cur != 0; ++hops) {
    if (hops > r.nodes) return -1;
    cur = r.via[cur];
    if (cur < 0) return -1;
  }
  return hops;
}

}  // namespace

std::string UtilityEvaluator::Init(const Scenario& s, const std::vector<int>& listed) {
  std::string err = Validate(s);
  if (!err.empty()) return err;
  const int nv = static_cast<int>(s.vehicles.size());
  std::vector<int> l = listed;
  if (l.empty())
    for (int i = 0; i < nv; ++i) l.push_back(i);
  std::set<int> seen;
  for (int i : l) {
    if (i < 0 || i >= nv) return "listed vehicle index out of range";
    if (!seen.insert(i).second) return "a vehicle is listed twice";
  }
  s_ = s;
  listed_ = l;
  n_ = static_cast<int>(l.size());
  steps_ = s.steps;
  targets_ = static_cast<int>(s.targets.size());
  max_range_ = s.link.MaxRange();
  plans_.assign(kMaxVehicles * kMaxSteps, 0.0);
  pos_.assign(kMaxVehicles * kMaxSteps, Vec3::Zero());
  lanes_ = (targets_ + kLanes - 1) / kLanes * kLanes;
  rows_.assign(static_cast<size_t>(kMaxVehicles) * steps_ * 4 * lanes_, 0.0);
  prior_.assign(16 * lanes_, 0.0);
  cv_.assign(lanes_, 0);
  group_cv_.assign(lanes_ / kLanes, 0);
  rssi_.assign(lanes_, 0);
  emitters_.assign(3 * lanes_, 0.0);
  for (int j = 0; j < targets_; ++j) {
    const TargetPrior& tg = s_.targets[j];
    if (tg.sensor != Sensor::kRssi) continue;
    const double scale = std::sqrt(s_.measurements_per_step) / s_.rssi_sigma_db;
    rssi_[j] = 1;
    emitters_[j] = tg.mean[0];
    emitters_[lanes_ + j] = tg.mean[1];
    emitters_[2 * lanes_ + j] = -10.0 * tg.mean[3] / std::log(10.0) * scale;
  }
  for (int j = 0; j < lanes_; ++j) {
    const TargetPrior& tg = s_.targets[j < targets_ ? j : 0];  // padding: copies of target 0
    for (int e = 0; e < 16; ++e) prior_[e * lanes_ + j] = tg.cov(e % 4, e / 4);
    cv_[j] = tg.sensor == Sensor::kBearing;
    group_cv_[j / kLanes] += cv_[j];
  }
  for (char& g : group_cv_) g = g == 0 ? 0 : g == kLanes ? 2 : 1;  // none, all, mixed
  means_.assign(kMaxTargets * kMaxSteps, Vec4::Zero());
  for (int j = 0; j < targets_; ++j)
    for (int t = 0; t < steps_; ++t)
      means_[j * kMaxSteps + t] = PredictMean(s_, s_.targets[j], t + 1);
  links_.assign(kMaxSteps * kMaxNodes * kMaxNodes, 0.0);
  beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  cand_pos_.assign(kMaxSteps, Vec3::Zero());
  cand_rows_.assign(static_cast<size_t>(steps_) * 4 * lanes_, 0.0);
  cand_beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  others_beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  others_apsp_.assign(kMaxSteps * kMaxVehicles * kMaxVehicles, 0.0);
  others_cand_ = -1;
  others_dirty_ = true;
  ++version_;
  for (Snapshot& sn : snaps_) {
    sn.slot = -1;
    sn.pos.assign(steps_, Vec3::Zero());
    sn.states.assign(steps_ * StateSize(lanes_), 0.0);
    sn.beta.assign(steps_ * kMaxVehicles, 0.0);
  }
  const double zeros[kMaxSteps] = {};
  for (int k = 0; k < n_; ++k) {
    std::copy(zeros, zeros + steps_, &plans_[k * kMaxSteps]);
    Rollout(s_.vehicles[listed_[k]], zeros, steps_, s_.dt_s, &pos_[k * kMaxSteps]);
    ComputeRows(k, &pos_[k * kMaxSteps], &rows_[static_cast<size_t>(k) * steps_ * 4 * lanes_]);
  }
  ComputeFixedLinks();
  dirty_ = true;
  return "";
}

void UtilityEvaluator::ComputeRows(int k, const Vec3* pos, double* rows, int t0,
                                   const double* beta) const {
  const TargetPrior* targets = s_.targets.data();
  const int lanes = lanes_, nt = targets_;
  const double listen2 = s_.listen_radius_m > 0 ? s_.listen_radius_m * s_.listen_radius_m : 0.0;
  // RSSI (the hot path): models::RssiJacobian inlined with the constant sqrt(m) / sigma folded
  // in; the emitter is stationary, so the mean is the same at every step. Tests hold this equal
  // to ScaledRow. One step at a time, the targets innermost (so the arithmetic vectorises), the
  // logarithms in a loop of their own.
  const double scale = std::sqrt(s_.measurements_per_step) / s_.rssi_sigma_db;
  const double k_log = -10.0 / std::log(10.0) * 0.5 * scale;  // -10 log10(r) = k log(r^2)
  constexpr double kMin2 = models::kMinRangeM * models::kMinRangeM;
  const double* ex = &emitters_[0];
  const double* ey = &emitters_[lanes];
  const double* ek = &emitters_[2 * lanes];  // k_pos = -10 alpha / ln 10 * scale
  const char* rssi = rssi_.data();
  for (int t = t0; t < steps_; ++t) {
    if (beta && !(beta[t * kMaxVehicles + k] > 0.0)) continue;  // not read (RunFilters)
    double* r0 = &rows[t * 4 * lanes];
    double* r1 = r0 + lanes;
    double* r2 = r1 + lanes;
    double* r3 = r2 + lanes;
    const double px = pos[t][0], py = pos[t][1], dz = pos[t][2];
    double rr[kMaxTargets];
    for (int j = 0; j < nt; ++j) {
      const double dx = ex[j] - px, dy = ey[j] - py;
      r0[j] = dx;
      r1[j] = dy;
      rr[j] = std::max(kMin2, dx * dx + dy * dy + dz * dz);
    }
    for (int j = 0; j < nt; ++j)
      if (rssi[j] && !(listen2 > 0 && rr[j] > listen2)) r3[j] = k_log * std::log(rr[j]);
    for (int j = 0; j < nt; ++j) {
      const bool out = listen2 > 0 && rr[j] > listen2;
      const double c = ek[j] / rr[j];
      r0[j] = out ? 0.0 : c * r0[j];
      r1[j] = out ? 0.0 : c * r1[j];
      r2[j] = out ? 0.0 : scale;
      r3[j] = out ? 0.0 : r3[j];
    }
    for (int j = 0; j < nt; ++j) {
      if (rssi[j]) continue;
      const Vec4 h = ScaledRow(s_, targets[j], means_[j * kMaxSteps + t], pos[t]);
      r0[j] = h[0];
      r1[j] = h[1];
      r2[j] = h[2];
      r3[j] = h[3];
    }
    // Padding lanes: copies of target 0 (see lanes_).
    for (int c = 0; c < 4; ++c)
      for (int j = nt; j < lanes; ++j) r0[c * lanes + j] = r0[c * lanes];
  }
}

void UtilityEvaluator::ComputeFixedLinks() {
  if (s_.comm != Comm::kMultihop) return;
  const int nn = n_ + 1;
  for (int t = 0; t < steps_; ++t) {
    double* m = &links_[t * kMaxNodes * kMaxNodes];
    for (int a = 0; a < nn; ++a) {
      m[a * nn + a] = 0.0;
      const Vec3& pa = a == 0 ? s_.base : pos_[(a - 1) * kMaxSteps + t];
      for (int b = a + 1; b < nn; ++b) {
        const double d = (pa - pos_[(b - 1) * kMaxSteps + t]).norm();
        const double beta = d > max_range_ ? 0.0 : s_.link.Beta(d);
        m[a * nn + b] = beta;
        m[b * nn + a] = beta;
      }
    }
  }
}

void UtilityEvaluator::SetPlan(int k, const double* u) {
  ++version_;
  std::copy(u, u + steps_, &plans_[k * kMaxSteps]);
  Vec3* pos = &pos_[k * kMaxSteps];
  Rollout(s_.vehicles[listed_[k]], u, steps_, s_.dt_s, pos);
  ComputeRows(k, pos, &rows_[static_cast<size_t>(k) * steps_ * 4 * lanes_]);
  if (s_.comm == Comm::kMultihop) {
    const int nn = n_ + 1, c = k + 1;
    for (int t = 0; t < steps_; ++t) {
      double* m = &links_[t * kMaxNodes * kMaxNodes];
      for (int a = 0; a < nn; ++a) {
        if (a == c) continue;
        const Vec3& pa = a == 0 ? s_.base : pos_[(a - 1) * kMaxSteps + t];
        const double d = (pa - pos[t]).norm();
        const double beta = d > max_range_ ? 0.0 : s_.link.Beta(d);
        m[a * nn + c] = beta;
        m[c * nn + a] = beta;
      }
    }
  }
  dirty_ = true;
  if (k != others_cand_) others_dirty_ = true;
}

void UtilityEvaluator::PrepareOthers(int c) {
  const int n = n_, nn = n + 1;
  double m[kMaxNodes * kMaxNodes];
  models::RouteSolver::Result r;
  for (int t = 0; t < steps_; ++t) {
    const double* links = &links_[t * kMaxNodes * kMaxNodes];
    // Routes without slot c: zero its links.
    std::copy(links, links + nn * nn, m);
    for (int a = 0; a < nn; ++a) m[a * nn + c + 1] = m[(c + 1) * nn + a] = 0.0;
    models::RouteSolver::SolveMatrix(m, nn, &r);
    double* ob = &others_beta_[t * kMaxVehicles];
    for (int k = 0; k < n; ++k) ob[k] = k == c ? 0.0 : r.beta[k + 1];
    // Best relay products between slots (Floyd-Warshall on max-product), slot c excluded.
    double* ap = &others_apsp_[t * kMaxVehicles * kMaxVehicles];
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        ap[a * kMaxVehicles + b] = a == c || b == c ? 0.0
                                   : a == b         ? 1.0
                                                    : links[(a + 1) * nn + (b + 1)];
    for (int via = 0; via < n; ++via) {
      if (via == c) continue;
      for (int a = 0; a < n; ++a) {
        const double av = ap[a * kMaxVehicles + via];
        if (!(av > 0.0)) continue;
        for (int b = 0; b < n; ++b)
          ap[a * kMaxVehicles + b] =
              std::max(ap[a * kMaxVehicles + b], av * ap[via * kMaxVehicles + b]);
      }
    }
  }
  others_cand_ = c;
  others_dirty_ = false;
}

void UtilityEvaluator::SetPlans(const Plan& by_vehicle) {
  for (int k = 0; k < n_; ++k) {
    const auto& u = by_vehicle.at(listed_[k]);
    double buf[kMaxSteps] = {};
    std::copy(u.begin(), u.begin() + std::min<int>(steps_, static_cast<int>(u.size())), buf);
    SetPlan(k, buf);
  }
}

void UtilityEvaluator::ComputeBetas(int cand, const Vec3* cand_pos, double* beta, int* hops) const {
  const int n = n_;
  switch (s_.comm) {
    case Comm::kPerfect:
      for (int t = 0; t < steps_; ++t)
        for (int k = 0; k < n; ++k) {
          beta[t * kMaxVehicles + k] = 1.0;
          if (hops) hops[t * kMaxVehicles + k] = 1;
        }
      return;
    case Comm::kDirect:
      for (int t = 0; t < steps_; ++t)
        for (int k = 0; k < n; ++k) {
          const Vec3& p = k == cand ? cand_pos[t] : pos_[k * kMaxSteps + t];
          const double d = (p - s_.base).norm();
          const double b = d > max_range_ ? 0.0 : s_.link.Beta(d);
          beta[t * kMaxVehicles + k] = b;
          if (hops) hops[t * kMaxVehicles + k] = b > 0 ? 1 : -1;
        }
      return;
    case Comm::kMultihop:
      break;
  }
  const int nn = n + 1;
  double m[kMaxNodes * kMaxNodes];
  models::RouteSolver::Result r;
  for (int t = 0; t < steps_; ++t) {
    const double* fixed = &links_[t * kMaxNodes * kMaxNodes];
    std::copy(fixed, fixed + nn * nn, m);
    if (cand >= 0) {
      const int c = cand + 1;
      const Vec3& pc = cand_pos[t];
      for (int a = 0; a < nn; ++a) {
        if (a == c) continue;
        const Vec3& pa = a == 0 ? s_.base : pos_[(a - 1) * kMaxSteps + t];
        const double d = (pa - pc).norm();
        const double b = d > max_range_ ? 0.0 : s_.link.Beta(d);
        m[a * nn + c] = b;
        m[c * nn + a] = b;
      }
    }
    models::RouteSolver::SolveMatrix(m, nn, &r);
    for (int k = 0; k < n; ++k) {
      beta[t * kMaxVehicles + k] = r.beta[k + 1];
      if (hops) hops[t * kMaxVehicles + k] = HopsFromVia(r, k + 1);
    }
  }
}

double UtilityEvaluator::RunFilters(int cand, const double* cand_rows, const double* beta,
                                    double* per_target, int t0, const double* start,
                                    double* record) const {
  FilterArgs a;
  a.t0 = t0;
  a.start = start;
  a.record = record;
  a.steps = steps_;
  a.slots = n_;
  a.cand = cand;
  a.targets = targets_;
  a.lanes = lanes_;
  a.rows = rows_.data();
  a.row_stride = static_cast<size_t>(steps_) * 4 * lanes_;
  a.cand_rows = cand_rows;
  a.beta = beta;
  a.prior = prior_.data();
  a.cv = cv_.data();
  a.group_cv = group_cv_.data();
  a.rssi_q = &s_.rssi_q_diag;
  a.bearing_q = &s_.bearing_q;
  a.dt = s_.dt_s;
  return BestFilter()(a, per_target);
}

double UtilityEvaluator::Evaluate() {
  if (dirty_) {
    ComputeBetas(-1, nullptr, beta_.data());
    dirty_ = false;
  }
  return RunFilters(-1, nullptr, beta_.data(), nullptr);
}

double UtilityEvaluator::EvaluateCandidate(int k, const double* u) {
  Vec3* pos = cand_pos_.data();
  Rollout(s_.vehicles[listed_[k]], u, steps_, s_.dt_s, pos);
  // The recorded candidate of this slot (see Snapshot) with the longest run of leading steps
  // flown bit for bit the same: L steps.
  int same = 0;
  Snapshot* from = nullptr;
  for (Snapshot& sn : snaps_) {
    if (sn.slot != k || sn.version != version_) continue;
    int l = 0;
    while (l < steps_ && std::memcmp(sn.pos[l].data(), pos[l].data(), 3 * sizeof(double)) == 0) ++l;
    if (!from || l > same) {
      same = l;
      from = &sn;
    }
  }
  double* beta = cand_beta_.data();
  if (s_.comm == Comm::kMultihop) {
    // The candidate's best route goes through a fixed slot m (or straight to the base); another
    // slot's best route either avoids the candidate or reaches it over fixed relays.
    if (others_dirty_ || others_cand_ != k) PrepareOthers(k);
    const int n = n_;
    double lc[kMaxVehicles];
    for (int t = std::max(0, same - 1); t < steps_; ++t) {
      const Vec3& pc = pos[t];
      const double* ob = &others_beta_[t * kMaxVehicles];
      const double* ap = &others_apsp_[t * kMaxVehicles * kMaxVehicles];
      const double db = (pc - s_.base).norm();
      double bc = db > max_range_ ? 0.0 : s_.link.Beta(db);
      bool any = false;
      for (int m = 0; m < n; ++m) {
        lc[m] = 0.0;
        if (m == k) continue;
        const double d = (pc - pos_[m * kMaxSteps + t]).norm();
        if (d > max_range_) continue;
        lc[m] = s_.link.Beta(d);
        if (lc[m] > 0.0) any = true;
        bc = std::max(bc, ob[m] * lc[m]);
      }
      double* b = &beta[t * kMaxVehicles];
      b[k] = bc;
      for (int a = 0; a < n; ++a) {
        if (a == k) continue;
        double via = 0.0;
        if (any && bc > 0.0)
          for (int m = 0; m < n; ++m) via = std::max(via, ap[a * kMaxVehicles + m] * lc[m]);
        b[a] = std::max(ob[a], bc * via);
      }
    }
  } else {
    if (dirty_) {
      ComputeBetas(-1, nullptr, beta_.data());
      dirty_ = false;
    }
    std::copy(beta_.begin(), beta_.begin() + steps_ * kMaxVehicles, beta);
    if (s_.comm == Comm::kDirect) {
      for (int t = std::max(0, same - 1); t < steps_; ++t) {
        const double d = (pos[t] - s_.base).norm();
        beta[t * kMaxVehicles + k] = d > max_range_ ? 0.0 : s_.link.Beta(d);
      }
    }
  }
  // Resume just before the candidate's measurement at step L if the earlier slots' delivery
  // probabilities at L are those of the snapshot (the state there depends on nothing else), else
  // at step L - 1 (where the candidate flew the same). With L = 0, any snapshot will do.
  const double* start = nullptr;
  int t0 = 0;
  auto earlier_same = [&](const Snapshot& sn, int t) {
    return std::memcmp(&sn.beta[t * kMaxVehicles], &beta[t * kMaxVehicles], k * sizeof(double)) ==
           0;
  };
  const size_t state_size = StateSize(lanes_);
  if (from) {
    if (same == steps_) {
      t0 = steps_ - 1;
    } else if (earlier_same(*from, same)) {
      t0 = same;
    } else {
      t0 = same - 1;
      if (same == 0)
        for (Snapshot& sn : snaps_)
          if (&sn != from && sn.slot == k && sn.version == version_ && earlier_same(sn, 0)) {
            from = &sn;
            t0 = 0;
          }
    }
    if (t0 >= 0) {
      start = &from->states[t0 * state_size];
      from->used = ++stamp_;
    } else {
      t0 = 0;
    }
  }
  // A candidate sharing no step with a snapshot is recorded in the one used least recently.
  Snapshot* rec = nullptr;
  auto start_of = [&](Snapshot* sn) { return start ? sn : nullptr; };
  if (same == 0) {
    for (Snapshot& sn : snaps_) {
      if (&sn == start_of(from)) continue;  // not the one the filters start from
      if (!rec) {
        rec = &sn;
        continue;
      }
      const bool stale = sn.slot != k || sn.version != version_;
      const bool rec_stale = rec->slot != k || rec->version != version_;
      if ((stale && !rec_stale) || (stale == rec_stale && sn.used < rec->used)) rec = &sn;
    }
    rec->slot = k;
    rec->version = version_;
    rec->used = ++stamp_;
    std::copy(pos, pos + steps_, rec->pos.begin());
    std::copy(beta, beta + steps_ * kMaxVehicles, rec->beta.begin());
  }
  ComputeRows(k, pos, cand_rows_.data(), t0, beta);
  return RunFilters(k, cand_rows_.data(), beta, nullptr, t0, start,
                    rec ? rec->states.data() : nullptr);
}

UtilityDetails UtilityEvaluator::Details() {
  UtilityDetails out;
  std::vector<double> beta(kMaxSteps * kMaxVehicles);
  std::vector<int> hops(kMaxSteps * kMaxVehicles);
  ComputeBetas(-1, nullptr, beta.data(), hops.data());
  out.per_target.assign(targets_, 0.0);
  out.utility = RunFilters(-1, nullptr, beta.data(), out.per_target.data());
  out.beta.assign(n_, std::vector<double>(steps_));
  out.hops.assign(n_, std::vector<int>(steps_));
  for (int k = 0; k < n_; ++k)
    for (int t = 0; t < steps_; ++t) {
      out.beta[k][t] = beta[t * kMaxVehicles + k];
      out.hops[k][t] = hops[t * kMaxVehicles + k];
    }
  return out;
}

}  // namespace meshsense::planning
