// EvaluatePlan, DeliveryProbabilities and ReferenceUtility: the utility of whole plans, and the
// direct (slow, obviously right) form the evaluator is tested against.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "common/models/bearing.h"
#include "common/models/rssi.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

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
