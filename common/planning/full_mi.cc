#include "common/planning/full_mi.h"

#include <cmath>
#include <limits>

#include "common/models/bearing.h"
#include "common/models/rssi.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

namespace {

struct Tree {
  int vehicles = 0;
  int slots = 0;
  bool cv = false;
  double dt = 1;
  Mat4 q_cv;
  Vec4 q_diag;
  const double* beta = nullptr;  // [t * vehicles + n]
  const Vec4* rows = nullptr;    // [t * vehicles + n], H / sigma * sqrt(measurements per step)

  // Expected information gathered from slot i on, given covariance p after slots < i.
  double Expect(int i, const Mat4& p_in) const {
    if (i == slots) return 0.0;
    Mat4 p = p_in;
    if (i % vehicles == 0) {  // a new step starts: time update
      if (cv) {
        const Mat4 f = models::CvTransition(dt);
        p = f * p * f.transpose() + q_cv;
      } else {
        p.diagonal() += q_diag;
      }
    }
    const double b = beta[i];
    double e = 0.0;
    if (b < 1.0) e += (1.0 - b) * Expect(i + 1, p);
    if (b > 0.0) {
      const Vec4& h = rows[i];
      const Vec4 v = p * h;
      const double s = h.dot(v);
      if (s > 0.0) {
        const Mat4 p_plus = p - (v * v.transpose()) / (1.0 + s);
        e += b * (0.5 * std::log1p(s) + Expect(i + 1, p_plus));
      } else {
        e += b * Expect(i + 1, p);
      }
    }
    return e;
  }
};

}  // namespace

double FullMutualInformation(const Scenario& s, const Plan& plan, std::vector<double>* per_target,
                             std::string* error) {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return std::numeric_limits<double>::quiet_NaN();
  };
  std::string err = Validate(s);
  if (!err.empty()) return fail(err);
  const int nv = static_cast<int>(s.vehicles.size()), T = s.steps;
  if (nv * T > kMaxFullMiSlots) return fail("too many measurement slots for full enumeration");
  if (static_cast<int>(plan.size()) != nv) return fail("plan has a different number of vehicles");
  for (const auto& u : plan)
    if (static_cast<int>(u.size()) != T) return fail("plan has the wrong length");

  std::vector<std::vector<Vec3>> pos(nv, std::vector<Vec3>(T));
  for (int n = 0; n < nv; ++n) Rollout(s.vehicles[n], plan[n].data(), T, s.dt_s, pos[n].data());
  std::vector<double> beta(nv * T);
  std::vector<Vec3> at(nv);
  for (int t = 0; t < T; ++t) {
    for (int n = 0; n < nv; ++n) at[n] = pos[n][t];
    DeliveryProbabilities(s, at.data(), nv, &beta[t * nv]);
  }
  std::vector<Vec4> rows(nv * T);
  double total = 0.0;
  if (per_target) per_target->clear();
  for (const TargetPrior& target : s.targets) {
    const bool cv = target.sensor == Sensor::kBearing;
    for (int t = 0; t < T; ++t) {
      const Vec4 mu = PredictMean(s, target, t + 1);
      for (int n = 0; n < nv; ++n) rows[t * nv + n] = ScaledRow(s, target, mu, pos[n][t]);
    }
    Tree tree;
    tree.vehicles = nv;
    tree.slots = nv * T;
    tree.cv = cv;
    tree.dt = s.dt_s;
    tree.q_cv = s.bearing_q;
    tree.q_diag = s.rssi_q_diag;
    tree.beta = beta.data();
    tree.rows = rows.data();
    const double jt = tree.Expect(0, target.cov);
    if (per_target) per_target->push_back(jt);
    total += jt;
  }
  return total;
}

}  // namespace meshsense::planning
