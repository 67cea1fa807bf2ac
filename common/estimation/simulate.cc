#include "common/estimation/simulate.h"

#include <algorithm>
#include <cmath>

#include "common/models/bearing.h"
#include "common/models/rssi.h"

namespace meshsense::estimation {

namespace {
constexpr double kTwoPi = 6.283185307179586477;
}

Trajectory Orbit(const OrbitOptions& o, double duration_s, double dt_s) {
  Trajectory t;
  if (!(dt_s > 0) || !(duration_s >= 0) || !(o.radius_m > 0)) return t;
  const int steps = static_cast<int>(std::floor(duration_s / dt_s + 1e-9));
  t.reserve(steps + 1);
  const double omega = o.v0_mps / o.radius_m * (o.clockwise ? 1.0 : -1.0);
  for (int k = 0; k <= steps; ++k) {
    const double tk = k * dt_s;
    // Clockwise seen from above with x North, y East: the bearing from the centre increases.
    const double th = o.phase_rad + omega * tk;
    SensorPose p;
    p.t_s = tk;
    p.position = Vec3(o.center[0] + o.radius_m * std::cos(th),
                      o.center[1] + o.radius_m * std::sin(th), o.altitude_m);
    // Velocity is along d/dth (cos th, sin th) = (cos(th + pi/2), sin(th + pi/2)) when clockwise.
    p.psi_rad = models::WrapAngle(th + (o.clockwise ? 0.25 : -0.25) * kTwoPi);
    t.push_back(p);
  }
  return t;
}

double SteerTowards(const models::Pose2& pose, const Eigen::Vector2d& target, double omega_max_rps,
                    double gain) {
  const double bearing = std::atan2(target[1] - pose.y_m, target[0] - pose.x_m);
  const double err = models::WrapAngle(bearing - pose.psi_rad);
  return std::clamp(gain * err, -omega_max_rps, omega_max_rps);
}

Trajectory WaypointPattern(const WaypointOptions& o, const models::Pose2& start, double duration_s,
                           double dt_s, Rng& rng) {
  Trajectory t;
  if (!(dt_s > 0) || !(duration_s >= 0)) return t;
  const auto draw = [&]() {
    const double r2min = o.min_radius_m * o.min_radius_m, r2max = o.max_radius_m * o.max_radius_m;
    const double r = std::sqrt(rng.Uniform(r2min, r2max));
    const double th = rng.Uniform(0, kTwoPi);
    return Eigen::Vector2d(o.center[0] + r * std::cos(th), o.center[1] + r * std::sin(th));
  };
  const int steps = static_cast<int>(std::floor(duration_s / dt_s + 1e-9));
  t.reserve(steps + 1);
  models::Pose2 pose = start;
  Eigen::Vector2d wp = draw();
  double leg_s = 0;
  for (int k = 0; k <= steps; ++k) {
    t.push_back(SensorPose{k * dt_s, Vec3(pose.x_m, pose.y_m, o.altitude_m), pose.psi_rad});
    const double d = std::hypot(wp[0] - pose.x_m, wp[1] - pose.y_m);
    if (d < o.capture_radius_m || leg_s > o.max_leg_s) {
      wp = draw();
      leg_s = 0;
    }
    const double u = SteerTowards(pose, wp, o.airframe.omega_max_rps, o.heading_gain);
    pose = models::UnicycleStep(pose, u, o.airframe.v0_mps, dt_s);
    leg_s += dt_s;
  }
  return t;
}

double SimulateRssi(const Vec4& emitter, const Vec3& sensor, double sigma_db, bool quantize,
                    Rng& rng) {
  double z = models::RssiPredict(emitter, sensor) + sigma_db * rng.Normal();
  if (quantize) z = models::ReceiverByteToDbm(models::DbmToReceiverByte(z));
  return z;
}

Vec3 PositionAt(const Trajectory& tr, double t_s) {
  if (tr.empty()) return Vec3::Zero();
  if (t_s <= tr.front().t_s) return tr.front().position;
  if (t_s >= tr.back().t_s) return tr.back().position;
  const auto it = std::upper_bound(tr.begin(), tr.end(), t_s,
                                   [](double t, const SensorPose& p) { return t < p.t_s; });
  const SensorPose& b = *it;
  const SensorPose& a = *(it - 1);
  const double f = (b.t_s > a.t_s) ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  return a.position + f * (b.position - a.position);
}

std::vector<RssiMeasurement> SimulateBeacons(const Trajectory& tr, const Vec4& emitter,
                                             const BeaconOptions& o, Rng& rng) {
  std::vector<RssiMeasurement> out;
  if (tr.empty() || !(o.rate_hz > 0)) return out;
  const double t0 = tr.front().t_s, t1 = tr.back().t_s;
  const int n = static_cast<int>(std::floor((t1 - t0) * o.rate_hz + 1e-9));
  out.reserve(n);
  uint64_t seq = o.first_seq;
  for (int k = 1; k <= n; ++k) {
    const double t = t0 + k / o.rate_hz;
    const Vec3 s = PositionAt(tr, t);
    const double dx = s[0] - emitter[0], dy = s[1] - emitter[1];
    if (dx * dx + dy * dy + s[2] * s[2] > o.listen_radius_m * o.listen_radius_m) continue;
    RssiMeasurement m;
    m.vehicle = o.vehicle;
    m.seq = seq++;
    m.stamp_ns = o.t0_ns + static_cast<int64_t>(std::llround(t * 1e9));
    m.sensor = s;
    m.rssi_dbm = SimulateRssi(emitter, s, o.sigma_db, o.quantize, rng);
    out.push_back(m);
  }
  return out;
}

Vec4 BenchmarkEmitter() { return Vec4(120.0, -80.0, models::kKappaTruth, models::kAlphaTruth); }

std::vector<RssiMeasurement> BenchmarkMeasurements(int n, uint64_t seed) {
  std::vector<RssiMeasurement> out;
  if (n <= 0) return out;
  out.reserve(n);
  Rng rng(seed);
  const Vec4 e = BenchmarkEmitter();
  for (uint32_t v = 0; static_cast<int>(out.size()) < n; ++v) {
    WaypointOptions wo;
    wo.center = e.head<2>();
    wo.altitude_m = (v % 2) ? 120.0 : 100.0;
    const double a = rng.Uniform(0, kTwoPi);
    const models::Pose2 start{e[0] + 400 * std::cos(a), e[1] + 400 * std::sin(a),
                              rng.Uniform(0, kTwoPi)};
    const Trajectory t = WaypointPattern(wo, start, 300.0, 0.2, rng);
    BeaconOptions bo;
    bo.vehicle = v;
    for (const auto& m : SimulateBeacons(t, e, bo, rng)) {
      if (static_cast<int>(out.size()) >= n) break;
      out.push_back(m);
    }
  }
  return out;
}

}  // namespace meshsense::estimation
