#include "services/sim/emulated_autopilot.h"
#include "common/util/units.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace meshsense::sim {

namespace {
constexpr double kLoiterBend = 2.0;   // atan(kLoiterBend (d - R) / R)
constexpr double kHeadingGain = 1.0;  // [1/s]
}  // namespace

const char* StateName(ApState s) {
  switch (s) {
    case ApState::kCruise:
      return "cruise";
    case ApState::kOffboard:
      return "offboard";
    case ApState::kLoiter:
      return "loiter";
    case ApState::kFailsafe:
      return "failsafe";
  }
  return "?";
}

double LoiterTurnRate(const models::Pose2& pose, double cx, double cy, double radius, int direction,
                      double v, double omega_max) {
  const double dx = pose.x_m - cx, dy = pose.y_m - cy;
  const double d = std::hypot(dx, dy);
  const double bearing = std::atan2(dy, dx);  // from the centre, North towards East
  const double dir = direction >= 0 ? 1.0 : -1.0;
  const double course = bearing + dir * (M_PI / 2 + std::atan(kLoiterBend * (d - radius) / radius));
  const double feed_forward = dir * v / radius * std::max(0.0, 1.0 - std::abs(d - radius) / radius);
  const double u = feed_forward + kHeadingGain * WrapAngle(course - pose.psi_rad);
  return std::clamp(u, -omega_max, omega_max);
}

EmulatedAutopilot::EmulatedAutopilot(const models::Airframe& airframe,
                                     const AutopilotSettings& settings, const models::Pose2& start,
                                     double altitude_m, ApState initial, int64_t t0_ns)
    : airframe_(airframe),
      settings_(settings),
      pose_(start),
      altitude_m_(altitude_m),
      target_altitude_m_(altitude_m),
      state_(initial) {
  if (initial == ApState::kLoiter || initial == ApState::kFailsafe) {
    cx_ = start.x_m;
    cy_ = start.y_m;
    radius_ = DefaultRadius();
  }
  (void)t0_ns;
}

double EmulatedAutopilot::DefaultRadius() const {
  if (settings_.default_loiter_radius_m > 0) return settings_.default_loiter_radius_m;
  return 1.5 * airframe_.v0_mps / airframe_.omega_max_rps;
}

double EmulatedAutopilot::bank_rad() const {
  return models::BankForTurnRate(airframe_.v0_mps, omega_);
}

bool EmulatedAutopilot::setpoint_valid(int64_t now_ns) const {
  return have_setpoint_ &&
         now_ns - last_setpoint_ns_ <= static_cast<int64_t>(settings_.offboard_timeout_s * 1e9);
}

bool EmulatedAutopilot::SetTurnRate(double u, int64_t now_ns) {
  if (!std::isfinite(u) || std::abs(u) > airframe_.omega_max_rps * (1 + 1e-3)) {
    ++setpoints_refused_;
    return false;
  }
  ++setpoints_valid_;
  command_ = std::clamp(u, -airframe_.omega_max_rps, airframe_.omega_max_rps);
  last_setpoint_ns_ = now_ns;
  have_setpoint_ = true;
  return true;
}

bool EmulatedAutopilot::SetBank(double bank, int64_t now_ns) {
  if (!std::isfinite(bank) || std::abs(bank) >= M_PI / 2) {
    ++setpoints_refused_;
    return false;
  }
  return SetTurnRate(models::TurnRateForBank(airframe_.v0_mps, bank), now_ns);
}

bool EmulatedAutopilot::RequestOffboard(int64_t now_ns) {
  if (!setpoint_valid(now_ns)) return false;
  if (state_ != ApState::kOffboard) Enter(ApState::kOffboard, now_ns, "offboard requested");
  return true;
}

bool EmulatedAutopilot::Loiter(double cx, double cy, double altitude_m, double radius_m,
                               bool clockwise, int64_t now_ns) {
  if (!std::isfinite(cx) || !std::isfinite(cy) || !std::isfinite(altitude_m)) return false;
  cx_ = cx;
  cy_ = cy;
  const double min_radius = 1.1 * airframe_.v0_mps / airframe_.omega_max_rps;
  radius_ =
      (std::isfinite(radius_m) && radius_m > 0) ? std::max(radius_m, min_radius) : DefaultRadius();
  direction_ = clockwise ? 1 : -1;
  target_altitude_m_ = altitude_m;
  char why[96];
  std::snprintf(why, sizeof why, "loiter commanded at (%.1f, %.1f) r %.0f m", cx, cy, radius_);
  Enter(ApState::kLoiter, now_ns, why);
  return true;
}

void EmulatedAutopilot::Enter(ApState s, int64_t now_ns, std::string why) {
  transitions_.push_back(
      {now_ns, state_, s, have_setpoint_ ? last_setpoint_ns_ : 0, std::move(why)});
  state_ = s;
}

std::vector<Transition> EmulatedAutopilot::TakeTransitions() {
  std::vector<Transition> out;
  out.swap(transitions_);
  return out;
}

void EmulatedAutopilot::Step(double dt, int64_t now_ns) {
  const int64_t step_start = now_ns - static_cast<int64_t>(std::llround(dt * 1e9));
  if (state_ == ApState::kOffboard && !setpoint_valid(step_start)) {
    cx_ = pose_.x_m;
    cy_ = pose_.y_m;
    radius_ = DefaultRadius();
    direction_ = 1;
    target_altitude_m_ = altitude_m_;
    char why[96];
    std::snprintf(why, sizeof why, "offboard loss: no valid setpoint for %.2f s",
                  settings_.offboard_timeout_s);
    Enter(ApState::kFailsafe, step_start, why);
  }
  double u = 0;
  switch (state_) {
    case ApState::kCruise:
      u = 0;
      break;
    case ApState::kOffboard:
      u = command_;
      break;
    case ApState::kLoiter:
    case ApState::kFailsafe:
      u = LoiterTurnRate(pose_, cx_, cy_, radius_, direction_, airframe_.v0_mps,
                         airframe_.omega_max_rps);
      break;
  }
  if (settings_.roll_time_constant_s > 0)
    omega_ += (u - omega_) * (1.0 - std::exp(-dt / settings_.roll_time_constant_s));
  else
    omega_ = u;
  pose_ = models::UnicycleStep(pose_, omega_, airframe_.v0_mps, dt);
  pose_.psi_rad = WrapAngle(pose_.psi_rad);
  const double climb = settings_.climb_rate_mps * dt;
  altitude_m_ += std::clamp(target_altitude_m_ - altitude_m_, -climb, climb);
}

}  // namespace meshsense::sim
