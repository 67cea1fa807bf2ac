// The emulated autopilot: offboard-loss failsafe (no valid setpoint for 1 s -> loiter), refused
// setpoints, the unicycle under constant turn rate, loiter guidance, and its MAVLink and CAN far
// ends.

#include "services/sim/emulated_autopilot.h"

#include <cmath>

#include <gtest/gtest.h>

#include "services/sim/autopilot_server.h"

namespace meshsense::sim {
namespace {

namespace mav = protocol::mavlink;
namespace can = protocol::can;

constexpr int64_t kSec = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000LL * kSec;
constexpr double kDt = 0.01;
constexpr int64_t kDtNs = 10'000'000;

class AutopilotFailsafe : public ::testing::Test {
 protected:
  AutopilotFailsafe()
      : ap_(models::Airframe::Tempest(), AutopilotSettings{}, {0, 0, 0}, 100, ApState::kCruise,
            kT0) {}
  /// Steps from t_ to `until`, calling `each(t)` before every step.
  template <class F>
  void RunUntil(int64_t until, F&& each) {
    while (t_ < until) {
      each(t_);
      t_ += kDtNs;
      ap_.Step(kDt, t_);
    }
  }
  void RunUntil(int64_t until) {
    RunUntil(until, [](int64_t) {});
  }
  EmulatedAutopilot ap_;
  int64_t t_ = kT0;
};

TEST_F(AutopilotFailsafe, NoValidSetpointForOneSecondMeansLoiter) {
  // Setpoints at 10 Hz for 5 s, OFFBOARD engaged after the first one.
  RunUntil(kT0 + 5 * kSec, [&](int64_t t) {
    if ((t - kT0) % (kSec / 10) == 0) ap_.SetTurnRate(0.1, t);
    if (t == kT0 + kSec / 10) {
      EXPECT_TRUE(ap_.RequestOffboard(t));
    }
  });
  ASSERT_EQ(ap_.state(), ApState::kOffboard);
  const int64_t last = ap_.last_setpoint_ns();
  EXPECT_EQ(last, kT0 + 5 * kSec - kSec / 10);
  ap_.TakeTransitions();
  RunUntil(last + kSec);
  EXPECT_EQ(ap_.state(), ApState::kOffboard) << "still within the 1 s timeout";
  RunUntil(last + kSec + 2 * kDtNs);
  ASSERT_EQ(ap_.state(), ApState::kFailsafe);
  const auto tr = ap_.TakeTransitions();
  ASSERT_EQ(tr.size(), 1u);
  EXPECT_EQ(tr[0].from, ApState::kOffboard);
  EXPECT_EQ(tr[0].to, ApState::kFailsafe);
  EXPECT_EQ(tr[0].last_setpoint_ns, last);
  EXPECT_GT(tr[0].t_ns - last, kSec);
  EXPECT_LE(tr[0].t_ns - last, kSec + kDtNs) << "detected within one physics step";
  // It orbits the point where it happened.
  const double cx = ap_.loiter_cx(), cy = ap_.loiter_cy();
  RunUntil(t_ + 120 * kSec);
  const double d = std::hypot(ap_.pose().x_m - cx, ap_.pose().y_m - cy);
  EXPECT_NEAR(d, ap_.loiter_radius_m(), 2.0);
}

TEST_F(AutopilotFailsafe, RefusedSetpointsDoNotHoldOffTheFailsafe) {
  ap_.SetTurnRate(0.0, t_);
  ASSERT_TRUE(ap_.RequestOffboard(t_));
  const int64_t last = t_;
  const double over = models::Airframe::Tempest().omega_max_rps * 1.5;
  RunUntil(last + 2 * kSec, [&](int64_t t) {
    if ((t - kT0) % (kSec / 10) == 0) {
      EXPECT_FALSE(ap_.SetTurnRate(std::nan(""), t));
      EXPECT_FALSE(ap_.SetTurnRate(over, t));
      EXPECT_FALSE(ap_.SetBank(INFINITY, t));
    }
  });
  EXPECT_EQ(ap_.state(), ApState::kFailsafe);
  EXPECT_EQ(ap_.setpoints_refused(), 60u);
  EXPECT_EQ(ap_.last_setpoint_ns(), last);
}

TEST_F(AutopilotFailsafe, OffboardIsRefusedWithoutASetpointStream) {
  EXPECT_FALSE(ap_.RequestOffboard(t_));
  ap_.SetTurnRate(0.1, t_);
  RunUntil(t_ + 2 * kSec);
  EXPECT_FALSE(ap_.RequestOffboard(t_)) << "the last setpoint is 2 s old";
  EXPECT_EQ(ap_.state(), ApState::kCruise);
  ap_.SetTurnRate(0.1, t_);
  EXPECT_TRUE(ap_.RequestOffboard(t_));
}

TEST_F(AutopilotFailsafe, FailsafeClearsWhenOffboardIsRequestedAgain) {
  ap_.SetTurnRate(0.1, t_);
  ap_.RequestOffboard(t_);
  RunUntil(t_ + 2 * kSec);
  ASSERT_EQ(ap_.state(), ApState::kFailsafe);
  ap_.SetTurnRate(-0.1, t_);
  EXPECT_TRUE(ap_.RequestOffboard(t_));
  EXPECT_EQ(ap_.state(), ApState::kOffboard);
}

TEST_F(AutopilotFailsafe, ConstantTurnRateFliesACircleOfRadiusVOverOmega) {
  const double omega = 0.2, v = 18;
  RunUntil(kT0 + 40 * kSec, [&](int64_t t) {
    if ((t - kT0) % (kSec / 10) == 0) ap_.SetTurnRate(omega, t);
    if (t == kT0) ap_.RequestOffboard(t);
  });
  // Centre of a right turn from heading 0 at the origin: (0, R).
  const double r = v / omega;
  EXPECT_NEAR(std::hypot(ap_.pose().x_m, ap_.pose().y_m - r), r, 1e-6);
}

TEST_F(AutopilotFailsafe, LoiterGuidanceSettlesOnTheCircleBothWays) {
  for (bool clockwise : {true, false}) {
    SCOPED_TRACE(clockwise);
    EmulatedAutopilot ap(models::Airframe::SkywalkerX8(), AutopilotSettings{}, {500, -300, 2.0},
                         120, ApState::kCruise, kT0);
    ASSERT_TRUE(ap.Loiter(0, 0, 100, 90, clockwise, kT0));
    int64_t t = kT0;
    double prev_psi = ap.pose().psi_rad, turned = 0;
    for (int i = 0; i < 120 * 100; ++i) {
      t += kDtNs;
      ap.Step(kDt, t);
      if (i > 90 * 100) turned += std::remainder(ap.pose().psi_rad - prev_psi, 2 * M_PI);
      prev_psi = ap.pose().psi_rad;
    }
    EXPECT_NEAR(std::hypot(ap.pose().x_m, ap.pose().y_m), 90, 1.0);
    EXPECT_NEAR(ap.altitude_m(), 100, 1e-9) << "climb-rate limited altitude hold";
    EXPECT_EQ(turned > 0, clockwise) << "clockwise turns right (heading increases)";
  }
}

TEST_F(AutopilotFailsafe, LoiterRadiusIsClampedToWhatTheAirframeCanFly) {
  ASSERT_TRUE(ap_.Loiter(0, 0, 100, 5, true, t_));
  const auto& a = models::Airframe::Tempest();
  EXPECT_NEAR(ap_.loiter_radius_m(), 1.1 * a.v0_mps / a.omega_max_rps, 1e-9);
  ASSERT_TRUE(ap_.Loiter(0, 0, 100, 0, true, t_));
  EXPECT_NEAR(ap_.loiter_radius_m(), 1.5 * a.v0_mps / a.omega_max_rps, 1e-9) << "default";
  EXPECT_FALSE(ap_.Loiter(std::nan(""), 0, 100, 80, true, t_));
}

// ---- the MAVLink far end ---------------------------------------------------------------------

std::vector<mav::Frame> Parse(const std::vector<uint8_t>& bytes) {
  mav::Parser p;
  std::vector<mav::Frame> out;
  p.Feed(bytes.data(), bytes.size(), [&](const mav::Frame& f) { out.push_back(f); });
  return out;
}

TEST_F(AutopilotFailsafe, MavlinkFarEndFollowsPx4Semantics) {
  protocol::LocalFrame frame;
  MavlinkAutopilotServer server(ap_, frame, 1, kT0);
  mav::Encoder gw(1, 191);
  std::vector<uint8_t> in, out;
  // OFFBOARD before any setpoint: temporarily rejected.
  mav::CommandLong mode;
  mode.command = mav::kCmdDoSetMode;
  mode.param1 = mav::kModeFlagCustomModeEnabled;
  mode.param2 = mav::kPx4MainOffboard;
  mode.target_system = 1;
  gw.Encode(mode, &in);
  server.Feed(in.data(), in.size(), t_, &out);
  auto frames = Parse(out);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].As<mav::CommandAck>().result, mav::kResultTemporarilyRejected);
  EXPECT_EQ(frames[0].As<mav::CommandAck>().target_component, 191);
  // A coordinated-turn setpoint, then OFFBOARD: accepted.
  in.clear();
  out.clear();
  const double omega = 0.25;
  mav::SetAttitudeTarget sat;
  sat.target_system = 1;
  sat.q = mav::QuaternionFromEuler(models::BankForTurnRate(18, omega), 0, 0.3);
  sat.type_mask = mav::kAttIgnoreRollRate | mav::kAttIgnorePitchRate | mav::kAttIgnoreYawRate;
  gw.Encode(sat, &in);
  gw.Encode(mode, &in);
  server.Feed(in.data(), in.size(), t_, &out);
  frames = Parse(out);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].As<mav::CommandAck>().result, mav::kResultAccepted);
  EXPECT_EQ(ap_.state(), ApState::kOffboard);
  ap_.Step(kDt, t_ + kDtNs);
  EXPECT_NEAR(ap_.turn_rate_rps(), omega, 1e-6) << "bank -> turn rate through float32";
  // A setpoint for another system is not ours.
  in.clear();
  sat.target_system = 2;
  gw.Encode(sat, &in);
  const uint64_t valid = ap_.setpoints_valid();
  server.Feed(in.data(), in.size(), t_, &out);
  EXPECT_EQ(ap_.setpoints_valid(), valid);
  // Telemetry in offboard, then after the failsafe: AUTO.LOITER + CRITICAL.
  out.clear();
  server.Telemetry(t_, true, &out);
  frames = Parse(out);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(mav::Px4MainMode(frames[0].As<mav::Heartbeat>().custom_mode), mav::kPx4MainOffboard);
  RunUntil(t_ + 2 * kSec);
  ASSERT_EQ(ap_.state(), ApState::kFailsafe);
  out.clear();
  server.Telemetry(t_, true, &out);
  const auto hb = Parse(out)[0].As<mav::Heartbeat>();
  EXPECT_EQ(mav::Px4SubMode(hb.custom_mode), mav::kPx4AutoLoiter);
  EXPECT_EQ(hb.system_status, mav::kMavStateCritical);
  // DO_REPOSITION: loiter about the commanded point.
  in.clear();
  out.clear();
  const protocol::Geodetic g = frame.ToGeodetic({-200, 300, 110});
  mav::CommandLong repo;
  repo.command = mav::kCmdDoReposition;
  repo.param1 = -1;
  repo.param2 = mav::kRepositionChangeMode;
  repo.param3 = 120;
  repo.param4 = 1;  // counter-clockwise
  repo.param5 = static_cast<float>(g.lat_deg);
  repo.param6 = static_cast<float>(g.lon_deg);
  repo.param7 = static_cast<float>(g.alt_m);
  repo.target_system = 1;
  gw.Encode(repo, &in);
  server.Feed(in.data(), in.size(), t_, &out);
  frames = Parse(out);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].As<mav::CommandAck>().command, mav::kCmdDoReposition);
  EXPECT_EQ(frames[0].As<mav::CommandAck>().result, mav::kResultAccepted);
  EXPECT_EQ(ap_.state(), ApState::kLoiter);
  EXPECT_NEAR(ap_.loiter_cx(), -200, 1.0);
  EXPECT_NEAR(ap_.loiter_cy(), 300, 1.0);
  EXPECT_EQ(ap_.loiter_radius_m(), 120);
  // Unknown commands are answered UNSUPPORTED.
  in.clear();
  out.clear();
  mav::CommandLong other;
  other.command = 400;  // arm/disarm: not emulated
  other.target_system = 1;
  gw.Encode(other, &in);
  server.Feed(in.data(), in.size(), t_, &out);
  EXPECT_EQ(Parse(out)[0].As<mav::CommandAck>().result, mav::kResultUnsupported);
}

// ---- the CAN far end -------------------------------------------------------------------------

TEST_F(AutopilotFailsafe, CanFarEndChecksTheLoiterCentreAndSequence) {
  protocol::LocalFrame frame;
  CanAutopilotServer server(ap_, frame, 2, kT0);
  std::vector<can::CanFrame> out;
  server.OnFrame(can::Encode(can::CcTurnRate{0, 0.1, 0.1, 18}, 2), t_, &out);
  server.OnFrame(can::Encode(can::CcSetMode{1, can::Mode::kOffboard}, 2), t_, &out);
  ASSERT_EQ(out.size(), 1u);
  auto ack = std::get<can::ApAck>(can::Decode(out[0], 2).message);
  EXPECT_EQ(ack.result, can::kAccepted);
  EXPECT_EQ(ack.mode, can::Mode::kOffboard);
  // Loiter whose check does not match the centre it follows: refused.
  out.clear();
  const protocol::Geodetic g = frame.ToGeodetic({100, 100, 0});
  const can::CcLoiterCenter c{g.lat_deg, g.lon_deg};
  server.OnFrame(can::Encode(c, 2), t_, &out);
  can::CcLoiter l{2, false, 90, 100, static_cast<uint16_t>(can::CenterCheck(c) ^ 1)};
  server.OnFrame(can::Encode(l, 2), t_, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<can::ApAck>(can::Decode(out[0], 2).message).result, can::kFailed);
  EXPECT_EQ(server.center_mismatches(), 1u);
  EXPECT_EQ(ap_.state(), ApState::kOffboard);
  // The right check, with one command frame lost before it (seq 3 skipped).
  out.clear();
  l.seq = 4;
  l.center_check = can::CenterCheck(c);
  server.OnFrame(can::Encode(l, 2), t_, &out);
  EXPECT_EQ(std::get<can::ApAck>(can::Decode(out[0], 2).message).result, can::kAccepted);
  EXPECT_EQ(ap_.state(), ApState::kLoiter);
  EXPECT_NEAR(ap_.loiter_cx(), 100, 0.05);
  EXPECT_EQ(server.command_seq_gaps(), 1u);
  // Telemetry: status first, then altitude, position, attitude.
  out.clear();
  server.Telemetry(t_, true, &out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(std::get<can::ApStatus>(can::Decode(out[0], 2).message).mode, can::Mode::kLoiter);
  // Garbage frames are counted, never acted on.
  can::CanFrame junk = can::Encode(can::CcSetMode{5, can::Mode::kOffboard}, 2);
  junk.dlc = 7;
  out.clear();
  server.OnFrame(junk, t_, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(server.decode_errors(), 1u);
}

}  // namespace
}  // namespace meshsense::sim
