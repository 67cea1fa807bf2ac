#include "common/planning/scenario.h"

#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>

#include "common/models/rssi.h"
#include "common/models/unicycle.h"

namespace meshsense::planning {

const char* CommName(Comm c) {
  switch (c) {
    case Comm::kPerfect:
      return "perfect";
    case Comm::kDirect:
      return "direct";
    case Comm::kMultihop:
      return "multihop";
  }
  return "?";
}

bool ParseComm(const std::string& name, Comm* out) {
  if (name == "perfect") return *out = Comm::kPerfect, true;
  if (name == "direct") return *out = Comm::kDirect, true;
  if (name == "multihop" || name == "multi-hop") return *out = Comm::kMultihop, true;
  return false;
}

namespace {

bool Finite(double v) { return std::isfinite(v); }

template <typename M>
bool AllFinite(const M& m) {
  return m.allFinite();
}

std::string CheckCov(const Mat4& p, const std::string& what) {
  if (!AllFinite(p)) return what + " has a non-finite entry";
  const double scale = p.cwiseAbs().maxCoeff();
  if ((p - p.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(scale, 1e-300))
    return what + " is not symmetric";
  Eigen::LLT<Mat4> llt(p);
  if (llt.info() != Eigen::Success) return what + " is not positive definite";
  for (int i = 0; i < 4; ++i)
    if (!(llt.matrixL()(i, i) > 0)) return what + " is not positive definite";
  return "";
}

}  // namespace

std::string Validate(const Scenario& s) {
  std::ostringstream e;
  if (s.vehicles.empty()) return "no vehicles";
  if (s.vehicles.size() > static_cast<size_t>(kMaxVehicles)) {
    e << "too many vehicles (" << s.vehicles.size() << " > " << kMaxVehicles << ")";
    return e.str();
  }
  if (s.targets.empty()) return "no targets";
  if (s.targets.size() > static_cast<size_t>(kMaxTargets)) {
    e << "too many targets (" << s.targets.size() << " > " << kMaxTargets << ")";
    return e.str();
  }
  if (s.steps < 1 || s.steps > kMaxSteps) {
    e << "horizon of " << s.steps << " steps outside 1.." << kMaxSteps;
    return e.str();
  }
  if (!Finite(s.dt_s) || s.dt_s <= 0) return "dt must be positive";
  if (!AllFinite(s.base)) return "base position is not finite";
  if (!Finite(s.rssi_sigma_db) || s.rssi_sigma_db <= 0) return "RSSI sigma must be positive";
  if (!Finite(s.bearing_sigma_rad) || s.bearing_sigma_rad <= 0)
    return "bearing sigma must be positive";
  if (!Finite(s.bearing_sensor_sigma_m) || s.bearing_sensor_sigma_m < 0)
    return "bearing sensor position sigma must be non-negative";
  if (!AllFinite(s.rssi_q_diag) || (s.rssi_q_diag.array() < 0).any())
    return "Q must be finite and non-negative";
  if (!AllFinite(s.bearing_q)) return "bearing Q is not finite";
  if (!Finite(s.listen_radius_m) || s.listen_radius_m < 0)
    return "listening radius must be non-negative";
  if (!Finite(s.measurements_per_step) || s.measurements_per_step < 0)
    return "measurements per step must be non-negative";
  if (s.link.kind == models::LinkModel::Kind::kErfc &&
      (!Finite(s.link.center_m) || !Finite(s.link.width_m) || s.link.width_m <= 0 ||
       !Finite(s.link.offset)))
    return "link model parameters must be finite with a positive width";
  if (!s.goals.empty() && s.goals.size() != s.vehicles.size()) return "one goal per vehicle";
  for (const auto& g : s.goals)
    if (!AllFinite(g)) return "a goal is not finite";
  if (!s.goal_pull.empty() && s.goal_pull.size() != s.goals.size()) return "one pull per goal";
  for (double w : s.goal_pull)
    if (!Finite(w) || w < 0) return "a goal's pull must be finite and non-negative";
  for (size_t i = 0; i < s.vehicles.size(); ++i) {
    const auto& v = s.vehicles[i];
    if (!Finite(v.x_m) || !Finite(v.y_m) || !Finite(v.z_m) || !Finite(v.psi_rad) ||
        !Finite(v.v0_mps) || !Finite(v.omega_max_rps)) {
      e << "vehicle " << i << " has a non-finite state";
      return e.str();
    }
    if (v.v0_mps < 0 || v.omega_max_rps < 0) {
      e << "vehicle " << i << " has a negative speed or turn-rate bound";
      return e.str();
    }
  }
  for (size_t j = 0; j < s.targets.size(); ++j) {
    const auto& t = s.targets[j];
    if (!AllFinite(t.mean)) {
      e << "target " << j << " has a non-finite mean";
      return e.str();
    }
    std::string c = CheckCov(t.cov, "target " + std::to_string(j) + " covariance");
    if (!c.empty()) return c;
  }
  return "";
}

void Rollout(const VehicleState& v, const double* u, int steps, double dt, Vec3* out) {
  // models::UnicycleStep with one sincos per step: the heading is carried as a unit vector and
  // rotated by the half-step angle twice (to psi + u dt / 2 for the chord, then to psi + u dt).
  double c = std::cos(v.psi_rad), s = std::sin(v.psi_rad), x = v.x_m, y = v.y_m;
  double last_u = 0.0, sh = 0.0, ch = 1.0, sinc = 1.0;
  for (int t = 0; t < steps; ++t) {
    if (t == 0 || u[t] != last_u) {
      last_u = u[t];
      const double half = 0.5 * u[t] * dt;
      sh = std::sin(half);
      ch = std::cos(half);
      sinc = std::abs(half) < 1e-4 ? 1.0 - half * half / 6.0 : sh / half;
    }
    const double cd = c * ch - s * sh, sd = s * ch + c * sh;
    const double d = v.v0_mps * sinc * dt;
    x += d * cd;
    y += d * sd;
    c = cd * ch - sd * sh;
    s = sd * ch + cd * sh;
    out[t] = Vec3(x, y, v.z_m);
  }
}

VehicleState Advance(const VehicleState& v, const double* u, int steps, double dt) {
  models::Pose2 p{v.x_m, v.y_m, v.psi_rad};
  for (int t = 0; t < steps; ++t) p = models::UnicycleStep(p, u[t], v.v0_mps, dt);
  VehicleState r = v;
  r.x_m = p.x_m;
  r.y_m = p.y_m;
  r.psi_rad = models::WrapAngle(p.psi_rad);
  return r;
}

Vec4 PredictMean(const Scenario& s, const TargetPrior& target, int t) {
  if (target.sensor == Sensor::kRssi) return target.mean;
  Vec4 m = target.mean;
  m[0] += m[2] * s.dt_s * t;
  m[1] += m[3] * s.dt_s * t;
  return m;
}

double MeasurementVariance(const Scenario& s, const TargetPrior& target, const Vec4& mean,
                           const Vec3& sensor) {
  if (target.sensor == Sensor::kRssi) return s.rssi_sigma_db * s.rssi_sigma_db;
  double r = s.bearing_sigma_rad * s.bearing_sigma_rad;
  if (s.bearing_sensor_sigma_m > 0) {
    const double dx = mean[0] - sensor[0], dy = mean[1] - sensor[1];
    r += s.bearing_sensor_sigma_m * s.bearing_sensor_sigma_m / std::max(dx * dx + dy * dy, 1e-6);
  }
  return r;
}

Vec4 ScaledRow(const Scenario& s, const TargetPrior& target, const Vec4& mean, const Vec3& p) {
  const double scale = std::sqrt(s.measurements_per_step / MeasurementVariance(s, target, mean, p));
  if (target.sensor == Sensor::kRssi) {
    if (s.listen_radius_m > 0) {
      const double dx = mean[0] - p[0], dy = mean[1] - p[1], dz = p[2];
      if (dx * dx + dy * dy + dz * dz > s.listen_radius_m * s.listen_radius_m) return Vec4::Zero();
    }
    return models::RssiJacobian(mean, p).transpose() * scale;
  }
  return models::BearingJacobian(mean, Eigen::Vector2d(p[0], p[1])).transpose() * scale;
}

Plan StraightPlan(const Scenario& s) {
  return Plan(s.vehicles.size(), std::vector<double>(s.steps, 0.0));
}

}  // namespace meshsense::planning
