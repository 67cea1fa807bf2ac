#include "common/validate/validate.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>

#include <Eigen/Eigenvalues>

namespace meshsense::validate {

namespace {

constexpr double kNs = 1e9;
constexpr size_t kMaxPlanSteps = 32;  // idl/vehicle.idl: sequence<double, 32>
constexpr size_t kMaxBatchSamples = 24;
constexpr size_t kMaxRanges = 32;

bool Finite(std::initializer_list<double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

Problem Fail(const char* type, const char* reason, std::string detail) {
  return {std::string("rejected_") + type + "_" + reason, std::move(detail)};
}

/// Empty when `stamp` is within [now - max_age, now + max_future] (or the clock is unknown).
std::string Window(int64_t stamp, int64_t now_ns, double max_age_s, double max_future_s) {
  if (stamp <= 0) return "stamp " + std::to_string(stamp) + " <= 0";
  if (now_ns <= 0) return "";
  // In double seconds: the difference of two int64 stamps can overflow.
  const double ahead = (static_cast<double>(stamp) - static_cast<double>(now_ns)) / kNs;
  if (ahead > max_future_s)
    return "stamp " + std::to_string(ahead) + " s ahead of the clock (limit " +
           std::to_string(max_future_s) + " s)";
  if (-ahead > max_age_s)
    return "stamp " + std::to_string(-ahead) + " s old (limit " + std::to_string(max_age_s) + " s)";
  return "";
}

bool InFrame(double x, double y, const Limits& l) {
  return std::isfinite(x) && std::isfinite(y) && std::abs(x) <= l.max_abs_xy_m &&
         std::abs(y) <= l.max_abs_xy_m;
}

bool InAltitude(double z, const Limits& l) {
  return std::isfinite(z) && z >= l.min_z_m && z <= l.max_z_m;
}

bool Angle(double a, const Limits& l) {
  return std::isfinite(a) && std::abs(a) <= l.max_abs_angle_rad;
}

/// An enum field's raw value. A received sample may hold any 32 bits there, outside the enum's
/// range: reading it as the enum type would be undefined, so the bits are copied out first.
template <class M, class E>
uint32_t RawEnum(const M& m, E& (M::*field)()) {
  static_assert(sizeof(E) == sizeof(uint32_t));
  uint32_t v;
  std::memcpy(&v, &(const_cast<M&>(m).*field)(), sizeof v);
  return v;
}

std::string Vehicle(uint32_t id) { return "vehicle " + std::to_string(id); }

}  // namespace

bool Limits::KnownVehicle(uint32_t id) const {
  if (!vehicles.empty()) return std::find(vehicles.begin(), vehicles.end(), id) != vehicles.end();
  return id >= 1 && id <= max_vehicle_id;
}

bool ValidCovariance(const double* c, double max_variance) {
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(c[i])) return false;
    m(i / 4, i % 4) = c[i];
  }
  double scale = 0;
  for (int i = 0; i < 4; ++i) {
    if (m(i, i) < 0 || m(i, i) > max_variance) return false;
    scale = std::max(scale, m(i, i));
  }
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      // |c_ij| <= sqrt(c_ii c_jj) for any PSD matrix; the tolerance covers rounding.
      if (std::abs(m(i, j) - m(j, i)) > 1e-6 * std::max(scale, 1e-300)) return false;
      if (std::abs(m(i, j)) > std::sqrt(m(i, i) * m(j, j)) * (1 + 1e-6) + 1e-300) return false;
    }
  // Eigenvalues of the symmetric part, scaled so that entries of very different units (x, y in
  // m^2, alpha dimensionless) are judged alike: D^-1/2 M D^-1/2 with D its diagonal.
  Eigen::Vector4d d;
  for (int i = 0; i < 4; ++i) d[i] = m(i, i) > 0 ? 1.0 / std::sqrt(m(i, i)) : 0.0;
  const Eigen::Matrix4d sym = 0.5 * (m + m.transpose());
  const Eigen::Matrix4d scaled = d.asDiagonal() * sym * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(scaled, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) return false;
  return eig.eigenvalues().minCoeff() >= -1e-9;
}

Problem Check(const msg::Plan& m, const Limits& l, int64_t now_ns) {
  const char* t = "plan";
  if (!l.KnownVehicle(m.vehicle_id()))
    return Fail(t, "vehicle", "unknown " + Vehicle(m.vehicle_id()));
  const std::string tag = Vehicle(m.vehicle_id()) + " epoch " + std::to_string(m.epoch()) + ": ";
  if (!std::isfinite(m.dt_s()) || m.dt_s() < l.min_plan_dt_s || m.dt_s() > l.max_plan_dt_s)
    return Fail(t, "dt",
                tag + "dt_s " + std::to_string(m.dt_s()) + " outside [" +
                    std::to_string(l.min_plan_dt_s) + ", " + std::to_string(l.max_plan_dt_s) +
                    "] s");
  const size_t n = m.turn_rates().size();
  if (n == 0 || n > kMaxPlanSteps || m.predicted().size() > kMaxPlanSteps)
    return Fail(t, "steps", tag + std::to_string(n) + " steps");
  if (m.dt_s() * static_cast<double>(n) > l.max_plan_horizon_s)
    return Fail(t, "steps", tag + "horizon " + std::to_string(m.dt_s() * n) + " s");
  for (double u : m.turn_rates())
    if (!std::isfinite(u) || std::abs(u) > l.max_turn_rate_rps)
      return Fail(t, "turn_rate", tag + "turn rate " + std::to_string(u) + " rad/s");
  if (!InFrame(m.x0_m(), m.y0_m(), l) || !Angle(m.psi0_rad(), l) ||
      !InAltitude(m.altitude_m(), l) || !std::isfinite(m.speed_mps()) || m.speed_mps() <= 0 ||
      m.speed_mps() > l.max_speed_mps || !Finite({m.utility(), m.planning_time_s()}))
    return Fail(t, "value", tag + "start pose, speed, altitude or utility out of range");
  for (const auto& p : m.predicted())
    if (!InFrame(p.x_m(), p.y_m(), l) || !Angle(p.psi_rad(), l))
      return Fail(t, "value", tag + "predicted point out of range");
  if (const std::string w = Window(m.start_ns(), now_ns, l.max_plan_age_s, l.max_plan_lead_s);
      !w.empty())
    return Fail(t, "stamp", tag + "start_ns: " + w);
  return {};
}

Problem Check(const msg::VehicleState& m, const Limits& l, int64_t now_ns) {
  const char* t = "state";
  if (!l.KnownVehicle(m.vehicle_id()))
    return Fail(t, "vehicle", "unknown " + Vehicle(m.vehicle_id()));
  if (!InFrame(m.x_m(), m.y_m(), l) || !InAltitude(m.z_m(), l) || !Angle(m.psi_rad(), l) ||
      !Angle(m.roll_rad(), l) || !std::isfinite(m.speed_mps()) || m.speed_mps() < 0 ||
      m.speed_mps() > l.max_speed_mps || !std::isfinite(m.turn_rate_rps()) ||
      std::abs(m.turn_rate_rps()) > l.max_turn_rate_rps ||
      RawEnum(m, &msg::VehicleState::mode) > static_cast<uint32_t>(msg::MODE_MANUAL))
    return Fail(t, "value", Vehicle(m.vehicle_id()) + ": pose, speed, rates or mode out of range");
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_state_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", Vehicle(m.vehicle_id()) + ": " + w);
  return {};
}

Problem Check(const msg::TargetEstimate& m, const Limits& l, int64_t now_ns) {
  const char* t = "estimate";
  const std::string tag = "emitter " + std::to_string(m.emitter_id()) + ": ";
  if (RawEnum(m, &msg::TargetEstimate::estimator) > static_cast<uint32_t>(msg::ESTIMATOR_PF))
    return Fail(t, "value", tag + "unknown estimator");
  const auto& x = m.mean();
  if (!InFrame(x[0], x[1], l) || !Finite({x[2], x[3]}))
    return Fail(t, "value", tag + "mean non-finite or outside the frame");
  if (!ValidCovariance(m.covariance().data(), l.max_variance))
    return Fail(t, "covariance", tag + "covariance non-finite, asymmetric or not PSD");
  if (m.late() > m.measurements()) return Fail(t, "value", tag + "more late than measurements");
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_estimate_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", tag + w);
  return {};
}

Problem Check(const msg::LinkModel& m, const Limits& l, int64_t now_ns) {
  const char* t = "link_model";
  if (!Finite({m.center_m(), m.width_m(), m.offset(), m.rmse(), m.log_likelihood()}) ||
      m.center_m() <= 0 || m.center_m() > l.max_link_m || m.width_m() <= 0 ||
      m.width_m() > l.max_link_m || m.offset() < 0 || m.offset() >= 1 ||
      RawEnum(m, &msg::LinkModel::source) > static_cast<uint32_t>(msg::LINK_BATMAN))
    return Fail(t, "value", "center, width or offset out of range");
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_message_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", w);
  return {};
}

Problem Check(const msg::BackfillRequest& m, const Limits& l, int64_t now_ns) {
  const char* t = "backfill";
  if (!l.KnownVehicle(m.vehicle_id()))
    return Fail(t, "vehicle", "unknown " + Vehicle(m.vehicle_id()));
  if (m.missing().size() > kMaxRanges || m.highest_seen() > l.max_seq)
    return Fail(t, "range", Vehicle(m.vehicle_id()) + ": too many ranges or highest_seen absurd");
  uint64_t span = 0;
  for (const auto& r : m.missing()) {
    if (r.first() == 0 || r.first() > r.last() || r.last() > l.max_seq)
      return Fail(t, "range",
                  Vehicle(m.vehicle_id()) + ": range [" + std::to_string(r.first()) + ", " +
                      std::to_string(r.last()) + "]");
    span += r.last() - r.first() + 1;
    if (span > l.max_backfill_span)
      return Fail(t, "range",
                  Vehicle(m.vehicle_id()) + ": asks for more than " +
                      std::to_string(l.max_backfill_span) + " seqs");
  }
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_message_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", Vehicle(m.vehicle_id()) + ": " + w);
  return {};
}

Problem Check(const msg::Heartbeat& m, const Limits& l, int64_t now_ns) {
  const char* t = "heartbeat";
  // Node 0 is the ground station; aircraft n's node is n.
  if (m.node_id() != 0 && !l.KnownVehicle(m.node_id()))
    return Fail(t, "node", "unknown node " + std::to_string(m.node_id()));
  const std::string tag = "node " + std::to_string(m.node_id()) + ": ";
  if (!InFrame(m.x_m(), m.y_m(), l) || !InAltitude(m.z_m(), l) || m.period_ms() == 0 ||
      m.period_ms() > 600'000)
    return Fail(t, "value", tag + "position or period out of range");
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_message_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", tag + w);
  return {};
}

Problem Check(const msg::MeasurementBatch& m, const Limits& l, int64_t now_ns) {
  const char* t = "batch";
  if (!l.KnownVehicle(m.vehicle_id()))
    return Fail(t, "vehicle", "unknown " + Vehicle(m.vehicle_id()));
  if (m.samples().size() > kMaxBatchSamples)
    return Fail(t, "value",
                Vehicle(m.vehicle_id()) + ": " + std::to_string(m.samples().size()) +
                    " samples in one chunk");
  for (const auto& s : m.samples())
    if (s.seq() == 0 || s.seq() > l.max_seq)
      return Fail(t, "seq", Vehicle(m.vehicle_id()) + ": seq " + std::to_string(s.seq()));
  if (const std::string w = Window(m.stamp_ns(), now_ns, l.max_message_age_s, l.max_future_s);
      !w.empty())
    return Fail(t, "stamp", Vehicle(m.vehicle_id()) + ": " + w);
  return {};
}

Problem Check(const msg::RssiMeasurement& m, const Limits& l, int64_t) {
  if (!l.KnownVehicle(m.vehicle_id()))
    return Fail("measurement", "vehicle", "unknown " + Vehicle(m.vehicle_id()));
  if (m.sample().seq() == 0 || m.sample().seq() > l.max_seq)
    return Fail("measurement", "seq",
                Vehicle(m.vehicle_id()) + ": seq " + std::to_string(m.sample().seq()));
  return {};
}

const char* CheckSample(const msg::RssiSample& s, const Limits& l, int64_t now_ns) {
  const double rssi = s.rssi_dbm();
  if (!std::isfinite(rssi) || rssi < l.min_rssi_dbm || rssi > l.max_rssi_dbm) return "bad_rssi";
  if (s.stamp_ns() <= 0 ||
      (now_ns > 0 &&
       (static_cast<double>(s.stamp_ns()) - static_cast<double>(now_ns)) / kNs > l.max_future_s))
    return "bad_stamp";
  if (!(s.flags() & 0x01)) return nullptr;  // no pose: held, not fused (the caller decides)
  const auto& p = s.pose();
  if (!std::isfinite(p.x_m()) || !std::isfinite(p.y_m()) || !std::isfinite(p.z_m()) ||
      !std::isfinite(p.psi_rad()) || std::abs(p.x_m()) > l.max_abs_xy_m ||
      std::abs(p.y_m()) > l.max_abs_xy_m || p.z_m() < l.min_z_m || p.z_m() > l.max_z_m)
    return "bad_pose";
  return nullptr;
}

}  // namespace meshsense::validate
