// GatewayCore with in-process inputs: plan flying by time, loiter when the plan runs out, refused
// setpoints, autopilot silence, the timing-order check, and the config reader.

#include "services/gateway/gateway_core.h"

#include <cmath>

#include <gtest/gtest.h>

#include "services/gateway/gateway_node.h"

namespace meshsense::gateway {
namespace {

using autopilot::ApMode;
using autopilot::GatewayActivity;

constexpr int64_t kSec = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000LL * kSec;
constexpr int64_t kTick = kSec / 10;

msg::Plan MakePlan(uint32_t epoch, int64_t start_ns, std::vector<double> rates, double dt = 1.0,
                   uint32_t vehicle = 1) {
  msg::Plan p;
  p.vehicle_id(vehicle);
  p.epoch(epoch);
  p.start_ns(start_ns);
  p.dt_s(dt);
  p.turn_rates(rates);
  p.speed_mps(18);
  return p;
}

class GatewayFailsafe : public ::testing::Test {
 protected:
  GatewayFailsafe() : core_(params_, health_, kT0) {}

  /// Autopilot alive in `mode`, at a position.
  void Telemetry(int64_t now, ApMode mode = ApMode::kOffboard, double x = 100, double y = 50) {
    core_.OnEvent(autopilot::ApHeartbeat{mode, true}, now);
    core_.OnEvent(autopilot::ApPosition{{x, y, 100}}, now);
    core_.OnEvent(autopilot::ApAttitude{0.1, 0, 0.5, 0.05}, now);
    core_.OnEvent(autopilot::ApSpeed{18, 18}, now);
  }
  /// Ticks at 10 Hz over [from, to), with telemetry each tick; returns the actions.
  std::vector<std::pair<int64_t, Actions>> Run(int64_t from, int64_t to,
                                               ApMode mode = ApMode::kOffboard) {
    std::vector<std::pair<int64_t, Actions>> out;
    for (int64_t t = from; t < to; t += kTick) {
      Telemetry(t, mode, 100 + static_cast<double>(t - kT0) * 1e-9, 50);
      out.emplace_back(t, core_.Tick(t));
    }
    return out;
  }

  GatewayParams params_;
  Health health_;
  GatewayCore core_;
};

TEST_F(GatewayFailsafe, FliesThePlanScheduleByTime) {
  core_.OnPlan(MakePlan(1, kT0, {0.1, -0.2, 0.3}), kT0);
  auto acts = Run(kT0, kT0 + 3 * kSec);
  ASSERT_EQ(acts.size(), 30u);
  for (const auto& [t, a] : acts) {
    ASSERT_TRUE(a.setpoint) << (t - kT0);
    const int step = static_cast<int>((t - kT0) / kSec);
    const double u = std::vector<double>{0.1, -0.2, 0.3}[static_cast<size_t>(step)];
    EXPECT_DOUBLE_EQ(a.setpoint->turn_rate_rps, u);
    EXPECT_NEAR(a.setpoint->bank_rad, std::atan(18 * u / models::kGravity), 1e-12);
    EXPECT_FALSE(a.loiter);
  }
  EXPECT_EQ(core_.activity(), GatewayActivity::kFlyingPlan);
  EXPECT_EQ(health_.Value("setpoints_sent"), 30u);
}

TEST_F(GatewayFailsafe, PlanRunningOutCommandsLoiterAtTheCurrentPosition) {
  core_.OnPlan(MakePlan(1, kT0, {0.1, 0.1, 0.1}), kT0);
  auto acts = Run(kT0, kT0 + 4 * kSec);
  int64_t first_loiter = -1;
  for (const auto& [t, a] : acts) {
    if (t < kT0 + 3 * kSec) {
      EXPECT_TRUE(a.setpoint);
      EXPECT_FALSE(a.loiter);
    } else {
      EXPECT_FALSE(a.setpoint) << "no setpoints after the plan's end";
      if (a.loiter && first_loiter < 0) {
        first_loiter = t;
        // The position at the plan's end (x grows 1 m per second in Run's telemetry).
        EXPECT_NEAR(a.loiter->center.x_m, 103, 1e-6);
        EXPECT_NEAR(a.loiter->center.y_m, 50, 1e-6);
        EXPECT_NEAR(a.loiter->center.z_m, 100, 1e-6);
        EXPECT_EQ(a.loiter->radius_m, params_.loiter_radius_m);
        EXPECT_TRUE(a.loiter->clockwise);
      }
    }
  }
  ASSERT_GE(first_loiter, 0) << "no loiter commanded";
  EXPECT_LE(first_loiter - (kT0 + 3 * kSec), params_.command_period_s * 1e9 + 1)
      << "within one command period of the plan's end";
  EXPECT_EQ(core_.activity(), GatewayActivity::kLoiter);
  // Unacknowledged: retried every command_retry_s.
  EXPECT_GE(health_.Value("loiter_commands"), 2u);
}

TEST_F(GatewayFailsafe, LoiterStopsRetryingOnceAcknowledgedOrInLoiter) {
  core_.OnPlan(MakePlan(1, kT0, {0.1}), kT0);
  Run(kT0, kT0 + kSec + kTick);
  EXPECT_EQ(health_.Value("loiter_commands"), 1u);
  core_.OnEvent(autopilot::ApAck{autopilot::ApCommand::kLoiter, true, 0}, kT0 + kSec + kTick);
  auto acts = Run(kT0 + kSec + kTick, kT0 + 3 * kSec, ApMode::kLoiter);
  for (const auto& [t, a] : acts) EXPECT_FALSE(a.loiter);
  EXPECT_EQ(health_.Value("loiter_commands"), 1u);
}

TEST_F(GatewayFailsafe, RefusedLoiterIsRetriedThenGivenUp) {
  params_.command_attempts = 3;
  GatewayCore core(params_, health_, kT0);
  core.OnPlan(MakePlan(1, kT0, {0.0}), kT0);
  int loiters = 0;
  for (int64_t t = kT0; t < kT0 + 5 * kSec; t += kTick) {
    core.OnEvent(autopilot::ApHeartbeat{ApMode::kOffboard, true}, t);
    core.OnEvent(autopilot::ApPosition{{0, 0, 100}}, t);
    const Actions a = core.Tick(t);
    if (a.loiter) {
      ++loiters;
      core.OnEvent(autopilot::ApAck{autopilot::ApCommand::kLoiter, false, 2}, t);
    }
  }
  EXPECT_EQ(loiters, 3);
  EXPECT_EQ(health_.Value("command_nacks"), 3u);
  EXPECT_EQ(health_.Value("command_timeouts"), 1u);
}

TEST_F(GatewayFailsafe, ASuccessorPlanMeansNoLoiter) {
  core_.OnPlan(MakePlan(1, kT0, {0.1, 0.1, 0.1, 0.1}), kT0);
  // Epoch 2 arrives early, starting 2 s in (a replanned tail).
  core_.OnPlan(MakePlan(2, kT0 + 2 * kSec, {-0.1, -0.1, -0.1}), kT0 + kSec);
  ASSERT_TRUE(core_.pending_plan());
  auto acts = Run(kT0, kT0 + 5 * kSec);
  for (const auto& [t, a] : acts) {
    ASSERT_TRUE(a.setpoint);
    EXPECT_FALSE(a.loiter);
    EXPECT_DOUBLE_EQ(a.setpoint->turn_rate_rps, t < kT0 + 2 * kSec ? 0.1 : -0.1);
  }
  EXPECT_EQ(core_.flying_epoch(), 2u);
}

TEST_F(GatewayFailsafe, APlanIsNotFlownPastTheStalenessLimit) {
  core_.OnPlan(MakePlan(1, kT0, std::vector<double>(10, 0.05)), kT0);
  auto acts = Run(kT0, kT0 + 10 * kSec);
  int64_t last_setpoint = 0, first_loiter = 0;
  for (const auto& [t, a] : acts) {
    if (a.setpoint) last_setpoint = t;
    if (a.loiter && !first_loiter) first_loiter = t;
  }
  EXPECT_EQ(last_setpoint, kT0 + 8 * kSec - kTick);
  EXPECT_EQ(first_loiter, kT0 + 8 * kSec);
}

TEST_F(GatewayFailsafe, NonFiniteOrOutOfLimitPlansAreRefusedAndCounted) {
  const double over = params_.airframe.omega_max_rps * 1.01;
  core_.OnPlan(MakePlan(1, kT0, {0.1, std::nan(""), 0.1}), kT0);
  core_.OnPlan(MakePlan(2, kT0, {0.1, over}), kT0);
  core_.OnPlan(MakePlan(3, kT0, {INFINITY}), kT0);
  core_.OnPlan(MakePlan(4, kT0, {0.1}, /*dt=*/0.0), kT0);
  core_.OnPlan(MakePlan(5, kT0, {}), kT0);
  EXPECT_EQ(health_.Value("plans_rejected"), 5u);
  EXPECT_EQ(health_.Value("setpoints_rejected"), 3u);
  EXPECT_FALSE(core_.current_plan());
  auto acts = Run(kT0, kT0 + kSec);
  for (const auto& [t, a] : acts) EXPECT_FALSE(a.setpoint);
  // Exactly at the limit is fine.
  core_.OnPlan(MakePlan(6, kT0 + kSec, {params_.airframe.omega_max_rps}), kT0 + kSec);
  EXPECT_EQ(health_.Value("plans_accepted"), 1u);
  // A bad plan never replaces a good one in force.
  core_.OnPlan(MakePlan(7, kT0 + kSec, {-over}), kT0 + kSec);
  ASSERT_TRUE(core_.current_plan());
  EXPECT_EQ(core_.current_plan()->epoch(), 6u);
  // Plans for other vehicles are not ours to judge.
  core_.OnPlan(MakePlan(8, kT0, {over}, 1.0, /*vehicle=*/2), kT0);
  EXPECT_EQ(health_.Value("plans_rejected"), 6u);
}

TEST_F(GatewayFailsafe, ExpiredAndOutOfOrderPlansAreIgnored) {
  core_.OnPlan(MakePlan(5, kT0 - 20 * kSec, {0.1, 0.1}), kT0);
  EXPECT_FALSE(core_.current_plan());
  core_.OnPlan(MakePlan(6, kT0, {0.1, 0.1, 0.1}), kT0);
  core_.OnPlan(MakePlan(4, kT0 - kSec, {0.2, 0.2, 0.2}), kT0);
  ASSERT_TRUE(core_.current_plan());
  EXPECT_EQ(core_.current_plan()->epoch(), 6u);
  // A re-delivered sample (transient local) changes nothing and counts nothing.
  core_.OnPlan(MakePlan(6, kT0, {0.1, 0.1, 0.1}), kT0);
  EXPECT_EQ(health_.Value("plans_accepted"), 1u);
  EXPECT_EQ(health_.Value("plans_rejected"), 2u);
}

TEST_F(GatewayFailsafe, OffboardIsRequestedUntilTheAutopilotIsInOffboard) {
  core_.OnPlan(MakePlan(1, kT0, std::vector<double>(5, 0.1)), kT0);
  int requests = 0;
  for (int64_t t = kT0; t < kT0 + 3 * kSec; t += kTick) {
    Telemetry(t, t < kT0 + 2 * kSec ? ApMode::kFailsafe : ApMode::kOffboard);
    const Actions a = core_.Tick(t);
    ASSERT_TRUE(a.setpoint);
    if (a.offboard) ++requests;
    if (t >= kT0 + 2 * kSec) {
      EXPECT_FALSE(a.offboard);
    }
  }
  EXPECT_EQ(requests, 4) << "every command_retry_s (0.5 s) for 2 s";
}

TEST_F(GatewayFailsafe, APilotInManualIsNeverOverridden) {
  core_.OnPlan(MakePlan(1, kT0, std::vector<double>(5, 0.1)), kT0);
  for (const auto& [t, a] : Run(kT0, kT0 + 3 * kSec, ApMode::kManual)) {
    EXPECT_TRUE(a.setpoint);
    EXPECT_FALSE(a.offboard);
  }
}

TEST_F(GatewayFailsafe, ThreeMissedHeartbeatsDegradeAndReconnect) {
  health_.SetState(msg::STATE_OK);
  core_.OnEvent(autopilot::ApHeartbeat{ApMode::kLoiter, true}, kT0);
  int reconnects = 0;
  int64_t degraded_at = 0;
  for (int64_t t = kT0; t < kT0 + 6 * kSec; t += kTick) {
    const Actions a = core_.Tick(t);
    if (a.reconnect) ++reconnects;
    if (!degraded_at && health_.state() == msg::STATE_DEGRADED) degraded_at = t;
  }
  EXPECT_EQ(degraded_at, kT0 + 3 * kSec + kTick) << "after 3 missed 1 Hz heartbeats";
  EXPECT_TRUE(core_.autopilot_silent());
  EXPECT_EQ(reconnects, 3) << "at 3.1, 4.1, 5.1 s: every reconnect period";
  EXPECT_NE(health_.detail().find("autopilot silent"), std::string::npos);
  core_.OnEvent(autopilot::ApHeartbeat{ApMode::kLoiter, true}, kT0 + 6 * kSec);
  EXPECT_FALSE(core_.autopilot_silent());
  EXPECT_EQ(health_.state(), msg::STATE_OK);
  EXPECT_FALSE(core_.Tick(kT0 + 6 * kSec).reconnect);
}

TEST_F(GatewayFailsafe, HeartbeatsGoOutAtOneHertz) {
  int n = 0;
  for (int64_t t = kT0; t < kT0 + 5 * kSec; t += kTick) n += core_.Tick(t).heartbeat ? 1 : 0;
  EXPECT_EQ(n, 5);
}

TEST_F(GatewayFailsafe, VehicleStateFromTelemetry) {
  EXPECT_FALSE(core_.TakeState(1));
  core_.OnPlan(MakePlan(9, kT0, {0.1, 0.1}), kT0);
  Telemetry(kT0 + kTick, ApMode::kOffboard, 12, -34);
  core_.Tick(kT0 + kTick);
  auto s = core_.TakeState(1);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->vehicle_id(), 1u);
  EXPECT_EQ(s->stamp_ns(), kT0 + kTick);
  EXPECT_EQ(s->x_m(), 12);
  EXPECT_EQ(s->y_m(), -34);
  EXPECT_EQ(s->z_m(), 100);
  EXPECT_EQ(s->psi_rad(), 0.5);
  EXPECT_EQ(s->turn_rate_rps(), 0.05);
  EXPECT_EQ(s->mode(), msg::MODE_OFFBOARD);
  EXPECT_EQ(s->plan_epoch(), 9u);
  EXPECT_FALSE(core_.TakeState(1)) << "nothing new since";
  core_.OnEvent(autopilot::ApHeartbeat{ApMode::kFailsafe, true}, kT0 + 2 * kTick);
  core_.OnEvent(autopilot::ApPosition{{13, -34, 100}}, kT0 + 2 * kTick);
  EXPECT_EQ(core_.TakeState(1)->mode(), msg::MODE_FAILSAFE);
  // Telemetry while the clock is not valid yet (stamped 0 by the node) is not published: a
  // restarted gateway used to send one VehicleState with stamp 0 that every reader rejected.
  core_.OnEvent(autopilot::ApPosition{{14, -34, 100}}, 0);
  EXPECT_FALSE(core_.TakeState(1));
  core_.OnEvent(autopilot::ApPosition{{15, -34, 100}}, kT0 + 3 * kTick);
  ASSERT_TRUE(core_.TakeState(1));
}

TEST(GatewayTimingOrder, StartUpCheckNamesTheBrokenLink) {
  GatewayParams p;
  std::string why;
  EXPECT_EQ(p.CheckOrder(&why), "") << why;
  p.plan_staleness_s = 10;
  EXPECT_EQ(p.CheckOrder(&why), "plan_staleness_s");
  p = GatewayParams{};
  p.autopilot_timeout_s = 9;
  EXPECT_EQ(p.CheckOrder(&why), "autopilot_timeout_s");
  p = GatewayParams{};
  p.command_period_s = 1.0;
  EXPECT_EQ(p.CheckOrder(&why), "command_rate_hz");
  EXPECT_NE(why.find("dead-man chain"), std::string::npos);
}

TEST(GatewayConfigTest, DefaultsAndOrderErrors) {
  const GatewayConfig c = GatewayConfig::FromConfig(Config::Empty().Section("gateway"), 3);
  EXPECT_EQ(c.params.vehicle_id, 3u);
  EXPECT_EQ(c.autopilot, "serial");
  EXPECT_EQ(c.mavlink.system_id, 3);
  EXPECT_EQ(c.mavlink.target_system, 3);
  ASSERT_EQ(c.can_filters.size(), 1u);
  EXPECT_EQ(c.can_filters[0].id, 3u);
  const Config bad = Config::FromString("gateway:\n  plan_staleness_s: 0.5\n", "gw.yaml");
  try {
    GatewayConfig::FromConfig(bad.Section("gateway"), 1);
    FAIL() << "accepted staleness below the autopilot timeout";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gw.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("gateway.autopilot_timeout_s"), std::string::npos) << what;
  }
  const Config filt = Config::FromString(
      "gateway:\n  autopilot: can\n  can:\n    filters:\n      - {id: \"0x021\", mask: "
      "\"0x7FF\"}\n",
      "f.yaml");
  const GatewayConfig fc = GatewayConfig::FromConfig(filt.Section("gateway"), 1);
  ASSERT_EQ(fc.can_filters.size(), 1u);
  EXPECT_EQ(fc.can_filters[0].id, 0x21u);
  EXPECT_EQ(fc.can_filters[0].mask, 0x7FFu);
  const Config badf =
      Config::FromString("gateway:\n  can:\n    filters:\n      - {id: zz}\n", "b.yaml");
  EXPECT_THROW(GatewayConfig::FromConfig(badf.Section("gateway"), 1), ConfigError);
}

}  // namespace
}  // namespace meshsense::gateway
