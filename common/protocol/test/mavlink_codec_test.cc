#include "common/protocol/mavlink.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace meshsense::protocol::mavlink {
namespace {

std::vector<Frame> ParseAll(Parser& p, const std::vector<uint8_t>& bytes, size_t chunk = 0) {
  std::vector<Frame> out;
  if (chunk == 0) chunk = bytes.size();
  for (size_t i = 0; i < bytes.size(); i += chunk)
    p.Feed(bytes.data() + i, std::min(chunk, bytes.size() - i),
           [&](const Frame& f) { out.push_back(f); });
  return out;
}

TEST(MavlinkCrc, KnownCheckValue) {
  // CRC-16/MCRF4XX check value of "123456789".
  const std::string s = "123456789";
  EXPECT_EQ(Crc(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0x6F91);
}

TEST(MavlinkCrc, HeartbeatFrameMatchesAHandComputedOne) {
  // A HEARTBEAT from sysid 1 compid 1, seq 0, type 1 (fixed wing), autopilot 12 (PX4),
  // base_mode 0x9D, custom_mode AUTO.LOITER, state ACTIVE: bytes fixed by make_corpus.py's
  // independent encoder (valid_heartbeat.hex).
  Heartbeat hb;
  hb.custom_mode = Px4CustomMode(kPx4MainAuto, kPx4AutoLoiter);
  hb.type = kMavTypeFixedWing;
  hb.autopilot = kMavAutopilotPx4;
  hb.base_mode = 0x9D;
  hb.system_status = kMavStateActive;
  Encoder enc(1, 1);
  const auto bytes = enc.Encode(hb);
  const std::vector<uint8_t> expected = {0xfd, 0x09, 0x00, 0x00, 0x00, 0x01, 0x01,
                                         0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x03,
                                         0x01, 0x0c, 0x9d, 0x04, 0x03, 0x3b, 0x6a};
  EXPECT_EQ(bytes, expected);
}

TEST(MavlinkCodec, EveryMessageRoundTrips) {
  Encoder enc(7, 191);
  std::vector<uint8_t> bytes;
  Heartbeat hb;
  hb.custom_mode = 0x06000000;
  hb.type = 18;
  hb.autopilot = 8;
  hb.system_status = 4;
  enc.Encode(hb, &bytes);
  GlobalPositionInt gp;
  gp.time_boot_ms = 123456;
  gp.lat = 401300000;
  gp.lon = -1052400000;
  gp.alt = 1800000;
  gp.relative_alt = 100000;
  gp.vx = -1800;
  gp.vy = 12;
  gp.vz = -3;
  gp.hdg = 35999;
  enc.Encode(gp, &bytes);
  LocalPositionNed lp;
  lp.time_boot_ms = 5;
  lp.x = 1.5f;
  lp.y = -2.25f;
  lp.z = -100.0f;
  lp.vx = 18;
  lp.vy = -0.5f;
  lp.vz = 0.125f;
  enc.Encode(lp, &bytes);
  Attitude at;
  at.time_boot_ms = 99;
  at.roll = 0.5f;
  at.pitch = -0.01f;
  at.yaw = -3.0f;
  at.rollspeed = 0.1f;
  at.pitchspeed = 0.2f;
  at.yawspeed = 0.3f;
  enc.Encode(at, &bytes);
  VfrHud hud;
  hud.airspeed = 18;
  hud.groundspeed = 17.5f;
  hud.alt = 1800;
  hud.climb = -0.25f;
  hud.heading = 359;
  hud.throttle = 55;
  enc.Encode(hud, &bytes);
  SetAttitudeTarget sat;
  sat.time_boot_ms = 1000;
  sat.q = QuaternionFromEuler(0.4, 0.0, 1.0);
  sat.body_yaw_rate = 0.2f;
  sat.thrust = 0.5f;
  sat.target_system = 7;
  sat.target_component = 1;
  sat.type_mask = kAttIgnoreRollRate | kAttIgnorePitchRate;
  sat.thrust_body = {0.1f, 0.0f, 0.3f};
  enc.Encode(sat, &bytes);
  CommandLong cl;
  cl.command = kCmdDoReposition;
  cl.param1 = -1;
  cl.param2 = kRepositionChangeMode;
  cl.param3 = 80;
  cl.param5 = 40.13f;
  cl.param6 = -105.24f;
  cl.param7 = 1800;
  cl.target_system = 7;
  cl.target_component = 1;
  cl.confirmation = 2;
  enc.Encode(cl, &bytes);
  CommandAck ack;
  ack.command = kCmdDoSetMode;
  ack.result = kResultDenied;
  ack.progress = 0;
  ack.result_param2 = -5;
  ack.target_system = 7;
  ack.target_component = 191;
  enc.Encode(ack, &bytes);

  for (size_t chunk : {size_t{0}, size_t{1}, size_t{7}}) {
    SCOPED_TRACE(chunk);
    Parser p;
    auto frames = ParseAll(p, bytes, chunk);
    ASSERT_EQ(frames.size(), 8u);
    EXPECT_EQ(p.stats().crc_errors, 0u);
    EXPECT_EQ(p.stats().bytes_skipped, 0u);
    EXPECT_EQ(p.stats().seq_gaps, 0u);
    for (size_t i = 0; i < frames.size(); ++i) {
      EXPECT_EQ(frames[i].sysid, 7);
      EXPECT_EQ(frames[i].compid, 191);
      EXPECT_EQ(frames[i].seq, i);
    }
    auto h = frames[0].As<Heartbeat>();
    EXPECT_EQ(h.custom_mode, 0x06000000u);
    EXPECT_EQ(h.type, 18);
    EXPECT_EQ(h.mavlink_version, 3);
    auto g = frames[1].As<GlobalPositionInt>();
    EXPECT_EQ(g.lat, gp.lat);
    EXPECT_EQ(g.lon, gp.lon);
    EXPECT_EQ(g.vx, gp.vx);
    EXPECT_EQ(g.hdg, gp.hdg);
    auto l = frames[2].As<LocalPositionNed>();
    EXPECT_EQ(l.z, -100.0f);
    EXPECT_EQ(l.vz, 0.125f);
    auto a = frames[3].As<Attitude>();
    EXPECT_EQ(a.yaw, -3.0f);
    EXPECT_EQ(a.yawspeed, 0.3f);
    auto v = frames[4].As<VfrHud>();
    EXPECT_EQ(v.groundspeed, 17.5f);
    EXPECT_EQ(v.throttle, 55);
    auto s = frames[5].As<SetAttitudeTarget>();
    EXPECT_EQ(s.q, sat.q);
    EXPECT_EQ(s.type_mask, sat.type_mask);
    EXPECT_EQ(s.thrust_body[2], 0.3f);
    auto c = frames[6].As<CommandLong>();
    EXPECT_EQ(c.command, kCmdDoReposition);
    EXPECT_EQ(c.param6, -105.24f);
    EXPECT_EQ(c.confirmation, 2);
    auto k = frames[7].As<CommandAck>();
    EXPECT_EQ(k.command, kCmdDoSetMode);
    EXPECT_EQ(k.result, kResultDenied);
    EXPECT_EQ(k.result_param2, -5);
    EXPECT_EQ(k.target_component, 191);
  }
}

TEST(MavlinkCodec, TrailingZerosAreTruncatedAndRestored) {
  CommandAck ack;
  ack.command = kCmdDoReposition;  // 192: low byte non-zero, the rest zero
  Encoder enc(1, 1);
  auto bytes = enc.Encode(ack);
  EXPECT_EQ(bytes[1], 1) << "payload truncated to the last non-zero byte";
  Parser p;
  auto frames = ParseAll(p, bytes);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].As<CommandAck>().command, kCmdDoReposition);
  EXPECT_EQ(frames[0].As<CommandAck>().result, 0);
  // An all-zero payload keeps one byte.
  Heartbeat zero;
  zero.mavlink_version = 0;
  EXPECT_EQ(enc.Encode(zero)[1], 1);
}

TEST(MavlinkCodec, QuaternionRoundTrip) {
  for (double roll : {-0.5, 0.0, 0.3}) {
    for (double yaw : {-3.0, 0.0, 1.2, 3.1}) {
      double r, pch, y;
      EulerFromQuaternion(QuaternionFromEuler(roll, 0.02, yaw), &r, &pch, &y);
      EXPECT_NEAR(r, roll, 1e-6);
      EXPECT_NEAR(pch, 0.02, 1e-6);
      EXPECT_NEAR(y, yaw, 1e-6);
    }
  }
}

TEST(MavlinkCodec, SeqWrapsWithoutCountingAGap) {
  Encoder enc(1, 1);
  std::vector<uint8_t> bytes;
  for (int i = 0; i < 600; ++i) enc.Encode(Heartbeat{}, &bytes);
  Parser p;
  EXPECT_EQ(ParseAll(p, bytes, 64).size(), 600u);
  EXPECT_EQ(p.stats().seq_gaps, 0u);
}

// ---- the malformed corpus -------------------------------------------------------------------

std::string CorpusDir() {
  const char* src = std::getenv("MESHSENSE_SOURCE_DIR");
  return std::string(src && *src ? src : MESHSENSE_SOURCE_DIR) + "/tests/corpus/mavlink";
}

struct CorpusCase {
  std::string name;
  std::vector<uint8_t> bytes;
  std::map<std::string, uint64_t> expect;
};

CorpusCase ReadCorpus(const std::filesystem::path& path) {
  CorpusCase c;
  c.name = path.filename().string();
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# expect:", 0) == 0) {
      std::istringstream is(line.substr(9));
      std::string kv;
      while (is >> kv) {
        const auto eq = kv.find('=');
        c.expect[kv.substr(0, eq)] = std::stoull(kv.substr(eq + 1));
      }
      continue;
    }
    if (!line.empty() && line[0] == '#') continue;
    std::istringstream is(line);
    std::string hex;
    while (is >> hex) c.bytes.push_back(static_cast<uint8_t>(std::stoul(hex, nullptr, 16)));
  }
  return c;
}

uint64_t Stat(const ParserStats& s, const std::string& name) {
  if (name == "frames") return s.frames;
  if (name == "v1_frames") return s.v1_frames;
  if (name == "crc_errors") return s.crc_errors;
  if (name == "unknown_msgid") return s.unknown_msgid;
  if (name == "bad_length") return s.bad_length;
  if (name == "bad_flags") return s.bad_flags;
  if (name == "bytes_skipped") return s.bytes_skipped;
  if (name == "seq_gaps") return s.seq_gaps;
  if (name == "signed_frames") return s.signed_frames;
  ADD_FAILURE() << "unknown counter " << name;
  return 0;
}

TEST(MavlinkCorpus, MalformedInputIsCountedAndSkipped) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(CorpusDir())) {
    if (entry.path().extension() != ".hex") continue;
    ++files;
    const CorpusCase c = ReadCorpus(entry.path());
    SCOPED_TRACE(c.name);
    ASSERT_FALSE(c.expect.empty()) << "no '# expect:' line";
    // Whole, and byte by byte: the same counts.
    for (size_t chunk : {size_t{0}, size_t{1}}) {
      Parser p;
      ParseAll(p, c.bytes, chunk);
      for (const auto& [k, v] : c.expect)
        EXPECT_EQ(Stat(p.stats(), k), v) << k << " chunk " << chunk;
    }
  }
  EXPECT_GE(files, 10) << CorpusDir();
}

TEST(MavlinkCorpus, RandomBytesNeverCrashAndValidFramesSurvive) {
  // Valid frames interleaved with seeded random garbage (start bytes included): the parser must
  // deliver most valid frames, count CRC errors, and never read out of bounds (ASan/UBSan builds).
  std::mt19937 rng(20240601);
  Encoder enc(1, 1);
  std::vector<uint8_t> bytes;
  int valid = 0;
  for (int i = 0; i < 2000; ++i) {
    if (rng() % 2) {
      Attitude a;
      a.time_boot_ms = static_cast<uint32_t>(i);
      a.roll = 0.1f;
      enc.Encode(a, &bytes);
      ++valid;
    } else {
      const int n = static_cast<int>(rng() % 40);
      for (int j = 0; j < n; ++j) {
        uint8_t b = static_cast<uint8_t>(rng());
        if (rng() % 8 == 0) b = kStxV2;
        bytes.push_back(b);
      }
    }
  }
  Parser p;
  size_t got = 0;
  for (size_t i = 0; i < bytes.size();) {
    const size_t n = std::min<size_t>(1 + rng() % 97, bytes.size() - i);
    p.Feed(bytes.data() + i, n, [&](const Frame& f) {
      if (f.msgid == Attitude::kId && f.As<Attitude>().roll == 0.1f) ++got;
    });
    i += n;
  }
  EXPECT_GT(p.stats().crc_errors + p.stats().bad_length + p.stats().bad_flags, 0u);
  EXPECT_GE(static_cast<double>(got), 0.9 * valid);
  EXPECT_LE(static_cast<int>(got), valid);
}

}  // namespace
}  // namespace meshsense::protocol::mavlink
