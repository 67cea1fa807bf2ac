#include "services/gateway/gateway_core.h"
#include "common/util/units.h"

#include <cmath>
#include <sstream>

#include <spdlog/spdlog.h>

namespace meshsense::gateway {

using autopilot::ApMode;
using autopilot::GatewayActivity;

namespace {}  // namespace

std::string GatewayParams::CheckOrder(std::string* why) const {
  std::ostringstream os;
  if (!(plan_horizon_s > plan_staleness_s)) {
    os << "must be less than plan_horizon_s (" << plan_horizon_s << " s), got " << plan_staleness_s
       << " s: the dead-man chain needs plan horizon > plan staleness > "
       << "autopilot timeout > command period";
    *why = os.str();
    return "plan_staleness_s";
  }
  if (!(plan_staleness_s > autopilot_timeout_s)) {
    os << "must be less than plan_staleness_s (" << plan_staleness_s << " s), got "
       << autopilot_timeout_s << " s: the dead-man chain needs plan horizon > plan staleness > "
       << "autopilot timeout > command period";
    *why = os.str();
    return "autopilot_timeout_s";
  }
  if (!(autopilot_timeout_s > command_period_s)) {
    os << "gives a command period of " << command_period_s << " s, not shorter than "
       << "autopilot_timeout_s (" << autopilot_timeout_s << " s): the dead-man chain needs plan "
       << "horizon > plan staleness > autopilot timeout > command period";
    *why = os.str();
    return "command_rate_hz";
  }
  return "";
}

GatewayCore::GatewayCore(const GatewayParams& params, Health& health, int64_t now_ns)
    : p_(params), health_(health), last_heartbeat_rx_ns_(now_ns) {
  for (const char* c : {"plans_accepted", "plans_rejected", "setpoints_sent", "setpoints_rejected",
                        "loiter_commands", "offboard_requests", "autopilot_heartbeats",
                        "autopilot_silent", "reconnects", "command_nacks", "command_timeouts"})
    health_.Counter(c);
}

int64_t GatewayCore::PlanEnd(const msg::Plan& p) const {
  const double length =
      std::min(static_cast<double>(p.turn_rates().size()) * p.dt_s(), p_.plan_staleness_s);
  return p.start_ns() + SecondsToNs(length);
}

bool GatewayCore::ValidTurnRate(double u) const {
  return std::isfinite(u) && std::abs(u) <= p_.airframe.omega_max_rps * (1.0 + p_.limit_tolerance);
}

uint32_t GatewayCore::flying_epoch() const {
  return activity_ == GatewayActivity::kFlyingPlan && current_ ? current_->epoch() : 0;
}

void GatewayCore::OnPlan(const msg::Plan& plan, int64_t now_ns) {
  if (const validate::Problem bad = validate::Check(plan, p_.limits, now_ns)) {
    if (plan.vehicle_id() == p_.vehicle_id) {
      health_.Counter("plans_rejected")++;
      uint64_t refused = 0;
      for (double u : plan.turn_rates()) refused += ValidTurnRate(u) ? 0 : 1;
      health_.Counter("setpoints_rejected") += refused;
    }
    health_.Reject(bad.counter, bad.detail + ": dropped");
    return;
  }
  if (plan.vehicle_id() != p_.vehicle_id) return;
  auto same = [&](const std::optional<msg::Plan>& o) {
    return o && o->epoch() == plan.epoch() && o->start_ns() == plan.start_ns();
  };
  if (same(current_) || same(pending_)) return;  // re-delivery (transient local)
  const std::string tag = "plan epoch " + std::to_string(plan.epoch());
  if (plan.turn_rates().empty() || !std::isfinite(plan.dt_s()) || plan.dt_s() <= 0 ||
      plan.dt_s() > 60 || plan.start_ns() <= 0) {
    health_.Counter("plans_rejected")++;
    health_.Reject("plan_malformed", tag + ": no steps, or dt/start out of range: rejected");
    return;
  }
  int bad = 0;
  for (double u : plan.turn_rates())
    if (!ValidTurnRate(u)) ++bad;
  if (bad > 0) {
    health_.Counter("plans_rejected")++;
    health_.Counter("setpoints_rejected") += static_cast<uint64_t>(bad);
    health_.Reject("plan_out_of_limits",
                   tag + ": " + std::to_string(bad) + " turn rate(s) non-finite or beyond " +
                       std::to_string(p_.airframe.omega_max_rps) + " rad/s: rejected");
    return;
  }
  if (now_ns >= PlanEnd(plan)) {
    health_.Counter("plans_rejected")++;
    health_.Reject("plan_expired", tag + ": already over when it arrived: ignored");
    return;
  }
  if (current_ && plan.start_ns() < current_->start_ns()) {
    health_.Counter("plans_rejected")++;
    health_.Reject("plan_out_of_order", tag + ": starts before the plan in force: ignored");
    return;
  }
  health_.Counter("plans_accepted")++;
  if (plan.start_ns() <= now_ns) {
    current_ = plan;
    if (pending_ && pending_->start_ns() <= plan.start_ns()) pending_.reset();
  } else if (!pending_ || plan.start_ns() >= pending_->start_ns()) {
    pending_ = plan;
  }
}

void GatewayCore::OnEvent(const autopilot::ApEvent& event, int64_t now_ns) {
  if (const auto* hb = std::get_if<autopilot::ApHeartbeat>(&event)) {
    health_.Counter("autopilot_heartbeats")++;
    last_heartbeat_rx_ns_ = now_ns;
    if (silent_) {
      silent_ = false;
      health_.SetState(msg::STATE_OK);
      spdlog::info("autopilot heartbeats are back");
    }
    mode_ = hb->mode;
    if (mode_ == ApMode::kLoiter && activity_ == GatewayActivity::kLoiter)
      loiter_wanted_ = false;  // it got there
  } else if (const auto* pos = std::get_if<autopilot::ApPosition>(&event)) {
    position_ = pos->p;
    position_ns_ = now_ns;
    have_position_ = true;
    position_published_ = false;
  } else if (const auto* att = std::get_if<autopilot::ApAttitude>(&event)) {
    attitude_ = *att;
    have_attitude_ = true;
  } else if (const auto* sp = std::get_if<autopilot::ApSpeed>(&event)) {
    airspeed_mps_ = sp->airspeed_mps;
    airspeed_ns_ = now_ns;
  } else if (const auto* ack = std::get_if<autopilot::ApAck>(&event)) {
    if (!ack->accepted) {
      health_.Counter("command_nacks")++;
      health_.Reject(
          "command_nack",
          std::string(ack->command == autopilot::ApCommand::kLoiter ? "loiter" : "offboard") +
              " refused by the autopilot (result " + std::to_string(ack->result) + "): retrying");
      return;
    }
    if (ack->command == autopilot::ApCommand::kLoiter) loiter_wanted_ = false;
  }
}

void GatewayCore::StartLoiter(int64_t now_ns) {
  activity_ = GatewayActivity::kLoiter;
  loiter_wanted_ = true;
  loiter_ = {0, now_ns};
  loiter_cmd_.reset();
  MakeLoiterCommand();
}

void GatewayCore::MakeLoiterCommand() {
  if (!have_position_) {
    health_.Reject("loiter_no_position", "plan ran out but no position known yet: waiting");
    return;
  }
  autopilot::LoiterCommand c;
  c.center = position_;
  c.radius_m = p_.loiter_radius_m;
  c.clockwise = p_.loiter_clockwise;
  loiter_cmd_ = c;
  spdlog::info("plan ran out without a successor: loiter at ({:.1f}, {:.1f}, {:.1f}) m, r {:.0f} m",
               c.center.x_m, c.center.y_m, c.center.z_m, c.radius_m);
}

Actions GatewayCore::Tick(int64_t now_ns) {
  Actions a;
  if (last_heartbeat_rx_ns_ <= 0) last_heartbeat_rx_ns_ = now_ns;  // the clock became valid
  if (now_ns >= next_heartbeat_tx_ns_) {
    a.heartbeat = true;
    next_heartbeat_tx_ns_ = now_ns + SecondsToNs(p_.heartbeat_period_s);
  }

  // Autopilot liveness.
  const int64_t silence = now_ns - last_heartbeat_rx_ns_;
  if (silence > SecondsToNs(p_.missed_heartbeats * p_.heartbeat_period_s)) {
    if (!silent_) {
      silent_ = true;
      health_.Counter("autopilot_silent")++;
      health_.SetState(msg::STATE_DEGRADED, "autopilot silent: no heartbeat for " +
                                                std::to_string(p_.missed_heartbeats) +
                                                " periods; reconnecting");
      health_.Reject("autopilot_silent", "no autopilot heartbeat for " +
                                             std::to_string(p_.missed_heartbeats) +
                                             " periods: degraded, reconnecting");
      next_reconnect_ns_ = now_ns;
    }
    if (now_ns >= next_reconnect_ns_) {
      a.reconnect = true;
      health_.Counter("reconnects")++;
      next_reconnect_ns_ = now_ns + SecondsToNs(p_.reconnect_period_s);
    }
  }

  // The plan in force.
  if (pending_ && now_ns >= pending_->start_ns()) {
    current_ = std::move(pending_);
    pending_.reset();
  }
  if (current_ && now_ns >= PlanEnd(*current_)) current_.reset();

  std::optional<double> u;
  if (current_) {
    const auto& rates = current_->turn_rates();
    const double t = static_cast<double>(now_ns - current_->start_ns()) * 1e-9;
    const size_t i =
        std::min(rates.size() - 1, static_cast<size_t>(std::max(0.0, t / current_->dt_s())));
    if (ValidTurnRate(rates[i])) {
      u = rates[i];
    } else {  // plans are checked on arrival; this guards the invariant
      health_.Counter("setpoints_rejected")++;
      health_.Reject("setpoint_out_of_limits", "refused a non-finite or out-of-limit setpoint");
      current_.reset();
    }
  }

  if (u) {
    if (activity_ != GatewayActivity::kFlyingPlan) offboard_ = {0, now_ns};
    activity_ = GatewayActivity::kFlyingPlan;
    loiter_wanted_ = false;
    loiter_cmd_.reset();
    const bool fresh =
        now_ns - airspeed_ns_ < SecondsToNs(p_.telemetry_timeout_s) && airspeed_mps_ > 1.0;
    const double v = fresh ? airspeed_mps_ : p_.airframe.v0_mps;
    autopilot::TurnRateSetpoint sp;
    sp.turn_rate_rps = *u;
    sp.airspeed_mps = p_.airframe.v0_mps;
    sp.bank_rad = std::clamp(models::BankForTurnRate(v, *u), -p_.airframe.max_bank_rad,
                             p_.airframe.max_bank_rad);
    sp.heading_rad = have_attitude_ ? attitude_.yaw_rad : 0.0;
    if (!std::isfinite(sp.bank_rad) || !std::isfinite(sp.heading_rad)) {
      health_.Counter("setpoints_rejected")++;
      health_.Reject("setpoint_non_finite", "refused a non-finite attitude setpoint");
    } else {
      a.setpoint = sp;
      health_.Counter("setpoints_sent")++;
      // A pilot who took over (a manual mode) is never fought: no OFFBOARD requests then.
      if (mode_ != ApMode::kOffboard && mode_ != ApMode::kManual && now_ns >= offboard_.next_ns) {
        a.offboard = true;
        health_.Counter("offboard_requests")++;
        offboard_.next_ns = now_ns + SecondsToNs(p_.command_retry_s);
      }
    }
  } else if (activity_ == GatewayActivity::kFlyingPlan) {
    StartLoiter(now_ns);
  }

  if (activity_ == GatewayActivity::kLoiter && !u && loiter_wanted_) {
    if (!loiter_cmd_) MakeLoiterCommand();
    if (loiter_cmd_ && now_ns >= loiter_.next_ns) {
      if (loiter_.attempts >= p_.command_attempts) {
        health_.Counter("command_timeouts")++;
        health_.Reject("loiter_timeout", "the autopilot never acknowledged the loiter command");
        loiter_wanted_ = false;
      } else {
        a.loiter = *loiter_cmd_;
        ++loiter_.attempts;
        loiter_.next_ns = now_ns + SecondsToNs(p_.command_retry_s);
        health_.Counter("loiter_commands")++;
      }
    }
  }
  return a;
}

std::optional<msg::VehicleState> GatewayCore::TakeState(uint32_t node_id) {
  // A position that arrived before the clock was valid (a restarted gateway before the first sim
  // clock sample: stamp 0) is not published; every reader would reject it as stale.
  if (!have_position_ || position_published_ || position_ns_ <= 0) return std::nullopt;
  position_published_ = true;
  msg::VehicleState s;
  s.vehicle_id(p_.vehicle_id);
  s.stamp_ns(position_ns_);
  s.node_id(node_id);
  s.x_m(position_.x_m);
  s.y_m(position_.y_m);
  s.z_m(position_.z_m);
  s.psi_rad(attitude_.yaw_rad);
  s.speed_mps(airspeed_mps_ > 0 ? airspeed_mps_ : p_.airframe.v0_mps);
  s.turn_rate_rps(attitude_.turn_rate_rps);
  s.roll_rad(attitude_.roll_rad);
  switch (mode_) {
    case ApMode::kOffboard:
      s.mode(msg::MODE_OFFBOARD);
      break;
    case ApMode::kLoiter:
      s.mode(msg::MODE_LOITER);
      break;
    case ApMode::kFailsafe:
      s.mode(msg::MODE_FAILSAFE);
      break;
    case ApMode::kManual:
      s.mode(msg::MODE_MANUAL);
      break;
    case ApMode::kUnknown:
      s.mode(msg::MODE_UNKNOWN);
      break;
  }
  s.plan_epoch(flying_epoch());
  return s;
}

}  // namespace meshsense::gateway
