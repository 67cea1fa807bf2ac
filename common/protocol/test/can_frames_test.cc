#include "common/protocol/can_frames.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

namespace meshsense::protocol::can {
namespace {

template <class T>
T RoundTrip(const T& m, uint8_t vehicle = 3) {
  const CanFrame f = Encode(m, vehicle);
  EXPECT_EQ(f.id & kVehicleMask, vehicle);
  EXPECT_FALSE(f.extended);
  const Decoded d = Decode(f, vehicle);
  EXPECT_EQ(d.error, DecodeError::kNone) << ToText(f);
  const T* out = std::get_if<T>(&d.message);
  EXPECT_NE(out, nullptr) << ToText(f);
  return out ? *out : T{};
}

TEST(CanFrames, IdentifiersFollowTheDocumentedLayout) {
  EXPECT_EQ(CanId(Msg::kApStatus, 1), 0x021u);
  EXPECT_EQ(CanId(Msg::kApPosition, 1), 0x041u);
  EXPECT_EQ(CanId(Msg::kCcTurnRate, 1), 0x221u);
  EXPECT_EQ(CanId(Msg::kCcSetMode, 31), 0x29Fu);
  EXPECT_LE(CanId(Msg::kCcSetMode, 31), kStandardIdMask);
}

TEST(CanFrames, StatusRoundTrip) {
  ApStatus s;
  s.mode = Mode::kFailsafe;
  s.armed = true;
  s.failsafe = true;
  s.setpoint_valid = false;
  s.seq = 200;
  s.last_command_seq = 17;
  s.uptime_ms = 4000000000u;
  const ApStatus r = RoundTrip(s);
  EXPECT_EQ(r.mode, Mode::kFailsafe);
  EXPECT_TRUE(r.armed);
  EXPECT_TRUE(r.failsafe);
  EXPECT_FALSE(r.setpoint_valid);
  EXPECT_EQ(r.seq, 200);
  EXPECT_EQ(r.last_command_seq, 17);
  EXPECT_EQ(r.uptime_ms, 4000000000u);
  EXPECT_EQ(ToText(Encode(s, 1)), "021#0303C81100286BEE");
}

TEST(CanFrames, FixedPointResolutionAndRange) {
  const ApPosition p = RoundTrip(ApPosition{40.1300123, -105.2400456});
  EXPECT_NEAR(p.lat_deg, 40.1300123, 0.6e-7);
  EXPECT_NEAR(p.lon_deg, -105.2400456, 0.6e-7);
  const ApAltSpeed a = RoundTrip(ApAltSpeed{120.04, 18.004, 17.995, -1.234});
  EXPECT_NEAR(a.rel_alt_m, 120.0, 1e-9);
  EXPECT_NEAR(a.airspeed_mps, 18.00, 1e-9);
  EXPECT_NEAR(a.groundspeed_mps, 18.00, 1e-9);  // 17.995 rounds half away from zero
  EXPECT_NEAR(a.climb_mps, -1.23, 1e-9);
  const ApAttitude t = RoundTrip(ApAttitude{-0.5236, 0.01, -0.1, 0.31416});
  EXPECT_NEAR(t.roll_rad, -0.5236, 0.5e-4);
  EXPECT_NEAR(t.heading_rad, 2 * M_PI - 0.1, 0.5e-4) << "heading wraps into [0, 2 pi)";
  EXPECT_NEAR(t.turn_rate_rps, 0.31416, 0.5e-4);
  // Saturation instead of wrap-around.
  const ApAltSpeed high = RoundTrip(ApAltSpeed{5000, 700, -3, 400});
  EXPECT_NEAR(high.rel_alt_m, 3276.7, 1e-9);
  EXPECT_NEAR(high.airspeed_mps, 655.35, 1e-9);
  EXPECT_NEAR(high.groundspeed_mps, 0, 1e-9);
  EXPECT_NEAR(high.climb_mps, 327.67, 1e-9);
}

TEST(CanFrames, CommandsRoundTrip) {
  const CcTurnRate tr = RoundTrip(CcTurnRate{9, -0.2, -0.2019, 18.0});
  EXPECT_EQ(tr.seq, 9);
  EXPECT_NEAR(tr.turn_rate_rps, -0.2, 1e-9);
  EXPECT_NEAR(tr.bank_rad, -0.2019, 1e-9);
  EXPECT_NEAR(tr.airspeed_mps, 18.0, 1e-9);
  const CcLoiterCenter c{40.1311, -105.2389};
  const CcLoiterCenter rc = RoundTrip(c);
  EXPECT_NEAR(rc.lat_deg, c.lat_deg, 1e-7);
  CcLoiter l;
  l.seq = 10;
  l.counter_clockwise = true;
  l.radius_m = 80;
  l.rel_alt_m = 100;
  l.center_check = CenterCheck(c);
  const CcLoiter rl = RoundTrip(l);
  EXPECT_EQ(rl.seq, 10);
  EXPECT_TRUE(rl.counter_clockwise);
  EXPECT_NEAR(rl.radius_m, 80, 1e-9);
  EXPECT_EQ(rl.center_check, CenterCheck(rc)) << "the check survives quantisation";
  EXPECT_NE(CenterCheck(c), CenterCheck({c.lat_deg + 1e-6, c.lon_deg}));
  const CcSetMode sm = RoundTrip(CcSetMode{11, Mode::kOffboard});
  EXPECT_EQ(sm.seq, 11);
  const ApAck ack = RoundTrip(ApAck{11, Msg::kCcSetMode, kDenied, Mode::kLoiter});
  EXPECT_EQ(ack.command, Msg::kCcSetMode);
  EXPECT_EQ(ack.result, kDenied);
  const CcStatus st = RoundTrip(CcStatus{1, 42, 65535});
  EXPECT_EQ(st.plan_epoch, 65535);
}

TEST(CanFrames, TextFormRoundTrips) {
  CanFrame f;
  ASSERT_TRUE(FromText("221#0001E803", &f));
  EXPECT_EQ(f.id, 0x221u);
  EXPECT_EQ(f.dlc, 4);
  EXPECT_EQ(ToText(f), "221#0001E803");
  ASSERT_TRUE(FromText("1ABCDEF0#11", &f));
  EXPECT_TRUE(f.extended);
  ASSERT_TRUE(FromText("021#R", &f));
  EXPECT_TRUE(f.rtr);
  ASSERT_TRUE(FromText("021#", &f));
  EXPECT_EQ(f.dlc, 0);
  for (const char* bad :
       {"", "#00", "8000#00", "021#0", "021#GG", "021#001122334455667788", "XYZ#00", "1234#00"})
    EXPECT_FALSE(FromText(bad, &f)) << bad;
}

std::string CorpusPath() {
  const char* src = std::getenv("MESHSENSE_SOURCE_DIR");
  return std::string(src && *src ? src : MESHSENSE_SOURCE_DIR) + "/tests/corpus/can/frames.txt";
}

// tests/corpus/can/frames.txt: "<candump frame> <expected result>" per line, for vehicle 1;
// "unparseable" marks lines that are not frames at all. Every line is counted by kind; nothing
// crashes; the counts match the expectations.
TEST(CanFramesCorpus, MalformedFramesAreCountedAndSkipped) {
  std::ifstream in(CorpusPath());
  ASSERT_TRUE(in) << CorpusPath();
  std::string line;
  std::map<std::string, int> counts;
  int lines = 0, ok = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::string text, expected;
    is >> text >> expected;
    ASSERT_FALSE(expected.empty()) << line;
    ++lines;
    CanFrame f;
    std::string got;
    if (!FromText(text, &f)) {
      got = "unparseable";
    } else {
      got = ErrorName(Decode(f, 1).error);
    }
    EXPECT_EQ(got, expected) << line;
    ++counts[got];
    if (got == "ok") ++ok;
  }
  EXPECT_GE(lines, 20);
  EXPECT_GE(ok, 5);
  EXPECT_GE(counts.size(), 8u);
}

TEST(CanFramesCorpus, RandomFramesNeverCrash) {
  std::mt19937 rng(7);
  int decoded = 0;
  for (int i = 0; i < 200000; ++i) {
    CanFrame f;
    f.id = rng() & 0x7FF;
    f.dlc = static_cast<uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    f.extended = rng() % 50 == 0;
    f.rtr = rng() % 50 == 0;
    if (Decode(f, static_cast<uint8_t>(1 + rng() % 31)).error == DecodeError::kNone) ++decoded;
  }
  EXPECT_GT(decoded, 0);
}

}  // namespace
}  // namespace meshsense::protocol::can
