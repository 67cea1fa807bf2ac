#pragma once
/// The gateway's logic without I/O: flies the current Plan's turn-rate schedule by time, decides
/// what to send to the autopilot each command period, turns telemetry into VehicleState, and
/// implements the gateway's links of the dead-man chain (docs/architecture.md):
///
///   plan horizon > plan staleness limit > autopilot offboard timeout > command period
///
/// - A plan is flown from start_ns for min(its length, plan_staleness_s); when it runs out without
///   a successor the gateway commands a loiter at the current position (and retries until the
///   autopilot acknowledges it or reports loiter).
/// - Setpoints outside the airframe's turn-rate limit or non-finite are refused and counted; a
///   plan carrying one is rejected whole (the previous plan stays in force).
/// - No autopilot heartbeat for `missed_heartbeats` heartbeat periods marks the service degraded
///   and asks for a reconnect every reconnect period until heartbeats return.
/// Times are the service Clock's (system or simulated) [ns since epoch].

#include <cstdint>
#include <optional>
#include <string>

#include "common/autopilot/autopilot_link.h"
#include "common/models/unicycle.h"
#include "common/service/health.h"
#include "common/validate/validate.h"
#include "meshsense/msg/vehicle.h"

namespace meshsense::gateway {

struct GatewayParams {
  uint32_t vehicle_id = 1;
  models::Airframe airframe = models::Airframe::Tempest();
  double command_period_s = 0.1;     ///< setpoint stream (10 Hz)
  double plan_horizon_s = 10.0;      ///< the planners' horizon (for the order check)
  double plan_staleness_s = 8.0;     ///< longest a plan is flown without a successor
  double autopilot_timeout_s = 1.0;  ///< the autopilot's offboard-loss timeout (COM_OF_LOSS_T)
  double heartbeat_period_s = 1.0;
  int missed_heartbeats = 3;
  double reconnect_period_s = 1.0;
  double loiter_radius_m = 80.0;
  bool loiter_clockwise = true;
  double command_retry_s = 0.5;      ///< resend an unacknowledged command after this
  int command_attempts = 10;         ///< then give up (the autopilot's own failsafe still applies)
  double telemetry_timeout_s = 1.0;  ///< airspeed older than this: use the airframe's v0
  double limit_tolerance = 1e-6;     ///< relative slack on omega_max
  validate::Limits limits;           ///< every Plan sample passes validate::Check first

  /// Empty when horizon > staleness > autopilot timeout > command period; otherwise the name of
  /// the first setting that breaks the order, and *why says how.
  std::string CheckOrder(std::string* why) const;
};

/// What to send this command period.
struct Actions {
  bool heartbeat = false;
  std::optional<autopilot::TurnRateSetpoint> setpoint;
  bool offboard = false;  ///< request OFFBOARD (after the setpoint)
  std::optional<autopilot::LoiterCommand> loiter;
  bool reconnect = false;  ///< close and re-open the link
};

class GatewayCore {
 public:
  /// `now_ns` starts the autopilot-silence timer (<= 0: at the first Tick, for a clock that is
  /// not valid yet).
  GatewayCore(const GatewayParams& params, Health& health, int64_t now_ns);

  /// A Plan sample (of any vehicle: each is validated and counted, others' are then ignored).
  void OnPlan(const msg::Plan& plan, int64_t now_ns);
  void OnEvent(const autopilot::ApEvent& event, int64_t now_ns);
  /// Every command period.
  Actions Tick(int64_t now_ns);
  /// The state to publish, when telemetry brought a new position since the last call.
  std::optional<msg::VehicleState> TakeState(uint32_t node_id);

  bool autopilot_silent() const { return silent_; }
  autopilot::ApMode autopilot_mode() const { return mode_; }
  autopilot::GatewayActivity activity() const { return activity_; }
  /// Epoch of the plan being flown (0: none).
  uint32_t flying_epoch() const;
  const std::optional<msg::Plan>& current_plan() const { return current_; }
  const std::optional<msg::Plan>& pending_plan() const { return pending_; }
  const GatewayParams& params() const { return p_; }
  /// The loiter the gateway commanded last (its centre is the position where the plan ran out).
  const std::optional<autopilot::LoiterCommand>& loiter_command() const { return loiter_cmd_; }

 private:
  struct Pending {
    int attempts = 0;
    int64_t next_ns = 0;
  };
  int64_t PlanEnd(const msg::Plan& p) const;
  bool ValidTurnRate(double u) const;
  void StartLoiter(int64_t now_ns);
  void MakeLoiterCommand();

  GatewayParams p_;
  Health& health_;
  std::optional<msg::Plan> current_, pending_;
  autopilot::GatewayActivity activity_ = autopilot::GatewayActivity::kIdle;

  // Telemetry.
  bool have_position_ = false, have_attitude_ = false;
  protocol::LocalPoint position_;
  int64_t position_ns_ = 0;
  bool position_published_ = true;
  autopilot::ApAttitude attitude_;
  double airspeed_mps_ = 0;
  int64_t airspeed_ns_ = 0;
  autopilot::ApMode mode_ = autopilot::ApMode::kUnknown;

  // Autopilot liveness.
  int64_t last_heartbeat_rx_ns_;
  bool silent_ = false;
  int64_t next_heartbeat_tx_ns_ = 0;
  int64_t next_reconnect_ns_ = 0;

  // Commands waiting for the autopilot.
  bool loiter_wanted_ = false;  ///< commanded, not yet acknowledged
  std::optional<autopilot::LoiterCommand> loiter_cmd_;
  Pending loiter_;
  Pending offboard_;
};

}  // namespace meshsense::gateway
