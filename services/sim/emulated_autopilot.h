#pragma once
/// The simulator's autopilot for one fixed-wing aircraft: the unicycle of thesis eq. 2.27-2.28
/// (fixed airspeed and altitude hold, turn-rate input) under a small mode machine with PX4's
/// offboard semantics. Pure: no I/O, time passed in [ns].
///
///   cruise   - the autopilot's own mode before offboard control: straight and level
///   offboard - flies the last valid turn-rate setpoint; entered on request when a valid setpoint
///              arrived within the offboard timeout (PX4 refuses OFFBOARD without a stream)
///   loiter   - orbits a commanded centre (MAV_CMD_DO_REPOSITION, or the CAN loiter command)
///   failsafe - offboard-loss failsafe: in offboard, no valid setpoint for offboard_timeout_s
///              (PX4 COM_OF_LOSS_T, default 1 s) -> orbit the position where it happened
///
/// A valid setpoint is finite with |u| <= omega_max (|bank| <= max bank); others are refused,
/// counted and do not refresh the offboard timer.

#include <cstdint>
#include <string>
#include <vector>

#include "common/models/unicycle.h"

namespace meshsense::sim {

struct AutopilotSettings {
  double offboard_timeout_s = 1.0;
  /// Loiter radius when a command gives none [m]; 0: 1.5 v0 / omega_max.
  double default_loiter_radius_m = 0;
  /// First-order lag of the turn rate behind its command [s]; 0: instant (the thesis model).
  double roll_time_constant_s = 0;
  double climb_rate_mps = 2.0;
};

enum class ApState : uint8_t { kCruise, kOffboard, kLoiter, kFailsafe };
const char* StateName(ApState s);

struct Transition {
  int64_t t_ns = 0;
  ApState from = ApState::kCruise, to = ApState::kCruise;
  int64_t last_setpoint_ns = 0;  ///< the last valid setpoint before it (0: none)
  std::string why;
};

/// Turn rate that brings a unicycle onto, and holds it on, a circle: course towards the tangent
/// bent in by atan(2 (d - R) / R), feed-forward v / R near the circle, clamped to +-omega_max.
/// `direction` +1 clockwise (turning right), -1 counter-clockwise.
double LoiterTurnRate(const models::Pose2& pose, double cx, double cy, double radius, int direction,
                      double v, double omega_max);

class EmulatedAutopilot {
 public:
  EmulatedAutopilot(const models::Airframe& airframe, const AutopilotSettings& settings,
                    const models::Pose2& start, double altitude_m, ApState initial, int64_t t0_ns);

  /// A turn-rate setpoint [rad/s]; false (refused, counted) when not finite or beyond omega_max.
  bool SetTurnRate(double u_rps, int64_t now_ns);
  /// A bank-angle setpoint [rad]: the coordinated turn g tan(bank) / v0.
  bool SetBank(double bank_rad, int64_t now_ns);
  /// OFFBOARD request; true when accepted.
  bool RequestOffboard(int64_t now_ns);
  /// Orbit (cx, cy) at altitude_m; radius <= 0 or non-finite: the default; clamped up to
  /// 1.1 v0 / omega_max. False when the centre or altitude is not finite.
  bool Loiter(double cx, double cy, double altitude_m, double radius_m, bool clockwise,
              int64_t now_ns);
  /// Advances dt_s, ending at now_ns.
  void Step(double dt_s, int64_t now_ns);

  const models::Pose2& pose() const { return pose_; }
  double altitude_m() const { return altitude_m_; }
  double turn_rate_rps() const { return omega_; }
  double bank_rad() const;
  double airspeed_mps() const { return airframe_.v0_mps; }
  ApState state() const { return state_; }
  bool setpoint_valid(int64_t now_ns) const;
  int64_t last_setpoint_ns() const { return last_setpoint_ns_; }
  double loiter_cx() const { return cx_; }
  double loiter_cy() const { return cy_; }
  double loiter_radius_m() const { return radius_; }
  const models::Airframe& airframe() const { return airframe_; }
  uint64_t setpoints_valid() const { return setpoints_valid_; }
  uint64_t setpoints_refused() const { return setpoints_refused_; }
  /// Mode changes since the last call.
  std::vector<Transition> TakeTransitions();

 private:
  void Enter(ApState s, int64_t now_ns, std::string why);
  double DefaultRadius() const;

  models::Airframe airframe_;
  AutopilotSettings settings_;
  models::Pose2 pose_;
  double altitude_m_, target_altitude_m_;
  double omega_ = 0;    // actual turn rate
  double command_ = 0;  // last valid offboard setpoint
  ApState state_;
  int64_t last_setpoint_ns_ = 0;
  bool have_setpoint_ = false;
  double cx_ = 0, cy_ = 0, radius_ = 0;
  int direction_ = 1;
  uint64_t setpoints_valid_ = 0, setpoints_refused_ = 0;
  std::vector<Transition> transitions_;
};

}  // namespace meshsense::sim
