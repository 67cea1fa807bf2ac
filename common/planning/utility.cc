#include "common/planning/utility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <Eigen/Cholesky>

#include "common/models/bearing.h"
#include "common/models/rssi.h"

namespace meshsense::planning {

namespace {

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

// P <- F P F^T + Q for the constant-velocity F = [I dt I; 0 I].
inline void PredictCv(double dt, const Mat4& q, Mat4* pp) {
  Mat4& p = *pp;
  // Columns then rows: A = F P, then A F^T.
  p.row(0) += dt * p.row(2);
  p.row(1) += dt * p.row(3);
  p.col(0) += dt * p.col(2);
  p.col(1) += dt * p.col(3);
  p += q;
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
  rows_.assign(kMaxVehicles * kMaxTargets * kMaxSteps, Vec4::Zero());
  means_.assign(kMaxTargets * kMaxSteps, Vec4::Zero());
  for (int j = 0; j < targets_; ++j)
    for (int t = 0; t < steps_; ++t)
      means_[j * kMaxSteps + t] = PredictMean(s_, s_.targets[j], t + 1);
  links_.assign(kMaxSteps * kMaxNodes * kMaxNodes, 0.0);
  beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  cand_pos_.assign(kMaxSteps, Vec3::Zero());
  cand_rows_.assign(kMaxTargets * kMaxSteps, Vec4::Zero());
  cand_beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  others_beta_.assign(kMaxSteps * kMaxVehicles, 0.0);
  others_apsp_.assign(kMaxSteps * kMaxVehicles * kMaxVehicles, 0.0);
  others_cand_ = -1;
  others_dirty_ = true;
  const double zeros[kMaxSteps] = {};
  for (int k = 0; k < n_; ++k) {
    std::copy(zeros, zeros + steps_, &plans_[k * kMaxSteps]);
    Rollout(s_.vehicles[listed_[k]], zeros, steps_, s_.dt_s, &pos_[k * kMaxSteps]);
    ComputeRows(k, &pos_[k * kMaxSteps], &rows_[k * kMaxTargets * kMaxSteps]);
  }
  ComputeFixedLinks();
  dirty_ = true;
  return "";
}

void UtilityEvaluator::ComputeRows(int k, const Vec3* pos, Vec4* rows) const {
  (void)k;
  const TargetPrior* targets = s_.targets.data();
  const double listen2 = s_.listen_radius_m > 0 ? s_.listen_radius_m * s_.listen_radius_m : 0.0;
  for (int j = 0; j < targets_; ++j) {
    Vec4* out = rows + j * kMaxSteps;
    if (targets[j].sensor != Sensor::kRssi) {
      for (int t = 0; t < steps_; ++t)
        out[t] = ScaledRow(s_, targets[j], means_[j * kMaxSteps + t], pos[t]);
      continue;
    }
    // RSSI (the hot path): models::RssiJacobian inlined with the constant sqrt(m) / sigma folded
    // in; the emitter is stationary, so the mean is the same at every step. Tests hold this equal
    // to ScaledRow.
    const Vec4& mu = targets[j].mean;
    const double scale = std::sqrt(s_.measurements_per_step) / s_.rssi_sigma_db;
    const double k_pos = -10.0 * mu[3] / std::log(10.0) * scale;
    const double k_log = -10.0 / std::log(10.0) * 0.5 * scale;  // -10 log10(r) = k log(r^2)
    constexpr double kMin2 = models::kMinRangeM * models::kMinRangeM;
    for (int t = 0; t < steps_; ++t) {
      const double dx = mu[0] - pos[t][0], dy = mu[1] - pos[t][1], dz = pos[t][2];
      const double r2 = std::max(kMin2, dx * dx + dy * dy + dz * dz);
      if (listen2 > 0 && r2 > listen2) {
        out[t].setZero();
        continue;
      }
      const double c = k_pos / r2;
      out[t] = Vec4(c * dx, c * dy, scale, k_log * std::log(r2));
    }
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
  std::copy(u, u + steps_, &plans_[k * kMaxSteps]);
  Vec3* pos = &pos_[k * kMaxSteps];
  Rollout(s_.vehicles[listed_[k]], u, steps_, s_.dt_s, pos);
  ComputeRows(k, pos, &rows_[k * kMaxTargets * kMaxSteps]);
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

double UtilityEvaluator::RunFilters(int cand, const Vec4* cand_rows, const double* beta,
                                    double* per_target) const {
  // Step-major with the targets innermost: the targets' filters are independent, so their
  // (latency-bound) rank-one updates overlap in the pipeline.
  const int n = n_, nt = targets_;
  Mat4 p[kMaxTargets];
  double prod[kMaxTargets], log_acc[kMaxTargets];
  bool cv[kMaxTargets];
  for (int j = 0; j < nt; ++j) {
    p[j] = s_.targets[j].cov;
    prod[j] = 1.0;
    log_acc[j] = 0.0;
    cv[j] = s_.targets[j].sensor == Sensor::kBearing;
  }
  const Vec4 q = s_.rssi_q_diag;
  for (int t = 0; t < steps_; ++t) {
    for (int j = 0; j < nt; ++j) {
      if (cv[j]) {
        PredictCv(s_.dt_s, s_.bearing_q, &p[j]);
      } else {
        p[j].diagonal() += q;
      }
    }
    for (int k = 0; k < n; ++k) {
      const double w = beta[t * kMaxVehicles + k];
      if (!(w > 0.0)) continue;
      const Vec4* rows = k == cand ? cand_rows + t : &rows_[k * kMaxTargets * kMaxSteps + t];
      for (int j = 0; j < nt; ++j) {
        const Vec4& h = rows[j * kMaxSteps];
        const Vec4 v = p[j] * h;
        const double sv = h.dot(v);
        if (!(sv > 0.0)) continue;
        const double d = 1.0 + w * sv;
        p[j].noalias() -= (w / d) * v * v.transpose();
        prod[j] *= d;
      }
    }
    for (int j = 0; j < nt; ++j)
      if (prod[j] > 1e200) {
        log_acc[j] += std::log(prod[j]);
        prod[j] = 1.0;
      }
  }
  double total = 0.0;
  for (int j = 0; j < nt; ++j) {
    const double jt = 0.5 * (log_acc[j] + std::log(prod[j]));
    if (per_target) per_target[j] = jt;
    total += jt;
  }
  return total;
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
  ComputeRows(k, pos, cand_rows_.data());
  double* beta = cand_beta_.data();
  if (s_.comm == Comm::kMultihop) {
    // The candidate's best route goes through a fixed slot m (or straight to the base); another
    // slot's best route either avoids the candidate or reaches it over fixed relays.
    if (others_dirty_ || others_cand_ != k) PrepareOthers(k);
    const int n = n_;
    double lc[kMaxVehicles];
    for (int t = 0; t < steps_; ++t) {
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
      for (int t = 0; t < steps_; ++t) {
        const double d = (pos[t] - s_.base).norm();
        beta[t * kMaxVehicles + k] = d > max_range_ ? 0.0 : s_.link.Beta(d);
      }
    }
  }
  return RunFilters(k, cand_rows_.data(), beta, nullptr);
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

namespace {

std::string CheckPlan(const Scenario& s, const Plan& plan) {
  if (plan.size() != s.vehicles.size()) return "plan has a different number of vehicles";
  for (size_t i = 0; i < plan.size(); ++i) {
    if (static_cast<int>(plan[i].size()) != s.steps)
      return "plan of vehicle " + std::to_string(i) + " has the wrong length";
    for (double u : plan[i])
      if (!std::isfinite(u)) return "plan of vehicle " + std::to_string(i) + " is not finite";
  }
  return "";
}

}  // namespace

double EvaluatePlan(const Scenario& s, const Plan& plan, UtilityDetails* details,
                    std::string* error) {
  UtilityEvaluator ev;
  std::string err = ev.Init(s);
  if (err.empty()) err = CheckPlan(s, plan);
  if (!err.empty()) {
    if (error) *error = err;
    return std::numeric_limits<double>::quiet_NaN();
  }
  ev.SetPlans(plan);
  if (details) {
    *details = ev.Details();
    return details->utility;
  }
  return ev.Evaluate();
}

void DeliveryProbabilities(const Scenario& s, const Vec3* positions, int count, double* beta,
                           int* hops) {
  std::vector<Vec3> nodes(count + 1);
  nodes[0] = s.base;
  for (int k = 0; k < count; ++k) nodes[k + 1] = positions[k];
  models::RouteSolver::Result r;
  switch (s.comm) {
    case Comm::kPerfect:
      for (int k = 0; k < count; ++k) {
        beta[k] = 1.0;
        if (hops) hops[k] = 1;
      }
      return;
    case Comm::kDirect:
      models::RouteSolver::SolveDirect(nodes.data(), count + 1, s.link, &r);
      break;
    case Comm::kMultihop:
      models::RouteSolver::Solve(nodes.data(), count + 1, s.link, &r);
      break;
  }
  for (int k = 0; k < count; ++k) {
    beta[k] = r.beta[k + 1];
    if (hops) hops[k] = r.Hops(k + 1);
  }
}

double ReferenceUtility(const Scenario& s, const Plan& plan, std::vector<double>* per_target) {
  const int nv = static_cast<int>(s.vehicles.size()), T = s.steps;
  std::vector<std::vector<Vec3>> pos(nv, std::vector<Vec3>(T));
  for (int n = 0; n < nv; ++n) Rollout(s.vehicles[n], plan[n].data(), T, s.dt_s, pos[n].data());
  std::vector<std::vector<double>> beta(T, std::vector<double>(nv));
  for (int t = 0; t < T; ++t) {
    std::vector<Vec3> p(nv);
    for (int n = 0; n < nv; ++n) p[n] = pos[n][t];
    DeliveryProbabilities(s, p.data(), nv, beta[t].data());
  }
  auto logdet = [](const Mat4& m) {
    Eigen::LLT<Mat4> llt(m);
    return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  };
  const Mat4 eye = Mat4::Identity();
  double total = 0.0;
  if (per_target) per_target->clear();
  for (const TargetPrior& target : s.targets) {
    const bool cv = target.sensor == Sensor::kBearing;
    const Mat4 phi = cv ? models::CvTransition(s.dt_s) : eye;
    const Mat4 q = cv ? s.bearing_q : Mat4(s.rssi_q_diag.asDiagonal());
    Mat4 m = target.cov.llt().solve(eye);  // M_0 = P_0^-1
    double jt = 0.0;
    for (int t = 0; t < T; ++t) {
      const Mat4 p_prev = m.llt().solve(eye);
      const Mat4 p_pred = phi * p_prev * phi.transpose() + q;
      const Mat4 m_minus = p_pred.llt().solve(eye);
      Mat4 m_plus = m_minus;
      const Vec4 mu = PredictMean(s, target, t + 1);
      for (int n = 0; n < nv; ++n) {
        Eigen::RowVector4d h;
        if (cv)
          h = models::BearingJacobian(mu, Eigen::Vector2d(pos[n][t][0], pos[n][t][1]));
        else
          h = models::RssiJacobian(mu, pos[n][t]);
        const double r = MeasurementVariance(s, target, mu, pos[n][t]);
        if (!cv && s.listen_radius_m > 0 && models::Range(mu, pos[n][t]) > s.listen_radius_m)
          continue;  // out of earshot
        m_plus += beta[t][n] * s.measurements_per_step * h.transpose() * h / r;
      }
      jt += 0.5 * (logdet(m_plus) - logdet(m_minus));
      m = m_plus;
    }
    if (per_target) per_target->push_back(jt);
    total += jt;
  }
  return total;
}

}  // namespace meshsense::planning
