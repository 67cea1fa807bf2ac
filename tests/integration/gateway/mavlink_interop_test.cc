// MAVLink interoperability: our codec (common/protocol/mavlink.h) against an independent
// implementation, the npm package node-mavlink, in both directions, run as a real Node.js process
// (tests/interop/mavlink_interop.mjs).

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/protocol/mavlink.h"
#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

namespace mav = protocol::mavlink;
using nlohmann::json;

class MavlinkInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    node_ = FindNode();
    ASSERT_FALSE(node_.empty()) << "Node.js is not installed (./deploy/test installs it)";
    interop_ = SourceDir() + "/tests/interop";
    ASSERT_TRUE(std::filesystem::exists(interop_ + "/node_modules/node-mavlink"))
        << "node-mavlink is not installed: run ./deploy/test, or `npm ci` in " << interop_;
    dir_ = MakeTempDir("mavinterop");
  }

  /// Runs the script; returns its exit status (stderr in the failure message).
  void RunScript(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {node_, interop_ + "/mavlink_interop.mjs"};
    argv.insert(argv.end(), args.begin(), args.end());
    Process p(argv);
    auto rc = p.Wait(60);
    ASSERT_TRUE(rc.has_value()) << "node did not finish";
    ASSERT_EQ(*rc, 0) << p.Stderr();
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  std::string node_, interop_, dir_;
};

std::string Hex(const std::vector<uint8_t>& bytes) {
  std::string s;
  char b[4];
  for (uint8_t v : bytes) {
    std::snprintf(b, sizeof b, "%02x ", v);
    s += b;
  }
  return s;
}

std::vector<uint8_t> FromHex(const std::string& line) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < line.size(); i += 2)
    out.push_back(static_cast<uint8_t>(std::stoul(line.substr(i, 2), nullptr, 16)));
  return out;
}

json Fields(const mav::Heartbeat& m) {
  return {{"custom_mode", m.custom_mode},     {"type", m.type},
          {"autopilot", m.autopilot},         {"base_mode", m.base_mode},
          {"system_status", m.system_status}, {"mavlink_version", m.mavlink_version}};
}
json Fields(const mav::GlobalPositionInt& m) {
  return {{"time_boot_ms", m.time_boot_ms},
          {"lat", m.lat},
          {"lon", m.lon},
          {"alt", m.alt},
          {"relative_alt", m.relative_alt},
          {"vx", m.vx},
          {"vy", m.vy},
          {"vz", m.vz},
          {"hdg", m.hdg}};
}
json Fields(const mav::LocalPositionNed& m) {
  return {{"time_boot_ms", m.time_boot_ms},
          {"x", m.x},
          {"y", m.y},
          {"z", m.z},
          {"vx", m.vx},
          {"vy", m.vy},
          {"vz", m.vz}};
}
json Fields(const mav::Attitude& m) {
  return {{"time_boot_ms", m.time_boot_ms},
          {"roll", m.roll},
          {"pitch", m.pitch},
          {"yaw", m.yaw},
          {"rollspeed", m.rollspeed},
          {"pitchspeed", m.pitchspeed},
          {"yawspeed", m.yawspeed}};
}
json Fields(const mav::VfrHud& m) {
  return {{"airspeed", m.airspeed}, {"groundspeed", m.groundspeed}, {"alt", m.alt},
          {"climb", m.climb},       {"heading", m.heading},         {"throttle", m.throttle}};
}
json Fields(const mav::SetAttitudeTarget& m) {
  return {{"time_boot_ms", m.time_boot_ms},
          {"q", json::array({m.q[0], m.q[1], m.q[2], m.q[3]})},
          {"body_roll_rate", m.body_roll_rate},
          {"body_pitch_rate", m.body_pitch_rate},
          {"body_yaw_rate", m.body_yaw_rate},
          {"thrust", m.thrust},
          {"target_system", m.target_system},
          {"target_component", m.target_component},
          {"type_mask", m.type_mask},
          {"thrust_body", json::array({m.thrust_body[0], m.thrust_body[1], m.thrust_body[2]})}};
}
json Fields(const mav::CommandLong& m) {
  return {{"param1", m.param1},
          {"param2", m.param2},
          {"param3", m.param3},
          {"param4", m.param4},
          {"param5", m.param5},
          {"param6", m.param6},
          {"param7", m.param7},
          {"command", m.command},
          {"target_system", m.target_system},
          {"target_component", m.target_component},
          {"confirmation", m.confirmation}};
}
json Fields(const mav::CommandAck& m) {
  return {{"command", m.command},
          {"result", m.result},
          {"progress", m.progress},
          {"result_param2", m.result_param2},
          {"target_system", m.target_system},
          {"target_component", m.target_component}};
}

json FieldsOf(const mav::Frame& f) {
  switch (f.msgid) {
    case mav::Heartbeat::kId:
      return Fields(f.As<mav::Heartbeat>());
    case mav::GlobalPositionInt::kId:
      return Fields(f.As<mav::GlobalPositionInt>());
    case mav::LocalPositionNed::kId:
      return Fields(f.As<mav::LocalPositionNed>());
    case mav::Attitude::kId:
      return Fields(f.As<mav::Attitude>());
    case mav::VfrHud::kId:
      return Fields(f.As<mav::VfrHud>());
    case mav::SetAttitudeTarget::kId:
      return Fields(f.As<mav::SetAttitudeTarget>());
    case mav::CommandLong::kId:
      return Fields(f.As<mav::CommandLong>());
    case mav::CommandAck::kId:
      return Fields(f.As<mav::CommandAck>());
  }
  return {};
}

/// The messages exactly as the gateway and the emulated autopilot send them, with values that
/// exercise signs, extremes and the extension fields.
struct Sample {
  std::string name;
  uint32_t id;
  json fields;
  std::function<void(mav::Encoder&, std::vector<uint8_t>*)> encode;
};

std::vector<Sample> Samples() {
  std::vector<Sample> s;
  auto add = [&](const std::string& name, auto m) {
    using T = decltype(m);
    s.push_back({name, T::kId, Fields(m),
                 [m](mav::Encoder& e, std::vector<uint8_t>* out) { e.Encode(m, out); }});
  };
  mav::Heartbeat hb;
  hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoLoiter);
  hb.type = mav::kMavTypeFixedWing;
  hb.autopilot = mav::kMavAutopilotPx4;
  hb.base_mode = mav::kModeFlagCustomModeEnabled | mav::kModeFlagSafetyArmed;
  hb.system_status = mav::kMavStateCritical;
  add("HEARTBEAT", hb);
  mav::Heartbeat gw;
  gw.type = mav::kMavTypeOnboardController;
  gw.autopilot = mav::kMavAutopilotInvalid;
  gw.system_status = mav::kMavStateActive;
  add("HEARTBEAT", gw);
  mav::GlobalPositionInt gp;
  gp.time_boot_ms = 4000000000u;
  gp.lat = 401300123;
  gp.lon = -1052400456;
  gp.alt = 1820000;
  gp.relative_alt = -1;
  gp.vx = -32768;
  gp.vy = 32767;
  gp.vz = -5;
  gp.hdg = 65535;
  add("GLOBAL_POSITION_INT", gp);
  mav::LocalPositionNed lp;
  lp.time_boot_ms = 1;
  lp.x = 1250.5f;
  lp.y = -461.25f;
  lp.z = -120.0f;
  lp.vx = 17.9f;
  lp.vy = -0.1f;
  lp.vz = 1e-7f;
  add("LOCAL_POSITION_NED", lp);
  mav::Attitude at;
  at.time_boot_ms = 77;
  at.roll = -0.5236f;
  at.pitch = 0.0123f;
  at.yaw = 3.14159f;
  at.rollspeed = -0.001f;
  at.pitchspeed = 0.15f;
  at.yawspeed = 0.27f;
  add("ATTITUDE", at);
  mav::VfrHud hud;
  hud.airspeed = 18.0f;
  hud.groundspeed = 21.5f;
  hud.alt = 1820.25f;
  hud.climb = -0.75f;
  hud.heading = -1;
  hud.throttle = 100;
  add("VFR_HUD", hud);
  mav::SetAttitudeTarget sat;
  sat.time_boot_ms = 123456;
  sat.q = mav::QuaternionFromEuler(-0.3, 0.0, 2.0);
  sat.body_yaw_rate = -0.2f;
  sat.thrust = 0.5f;
  sat.target_system = 3;
  sat.target_component = 1;
  sat.type_mask = mav::kAttIgnoreRollRate | mav::kAttIgnorePitchRate | mav::kAttIgnoreYawRate;
  add("SET_ATTITUDE_TARGET", sat);
  mav::SetAttitudeTarget ext = sat;
  ext.thrust_body = {0.0f, 0.25f, -1.0f};
  add("SET_ATTITUDE_TARGET", ext);
  mav::CommandLong repo;
  repo.command = mav::kCmdDoReposition;
  repo.param1 = -1;
  repo.param2 = mav::kRepositionChangeMode;
  repo.param3 = 80;
  repo.param4 = 0;
  repo.param5 = 40.1311f;
  repo.param6 = -105.2389f;
  repo.param7 = 1800;
  repo.target_system = 3;
  repo.target_component = 1;
  repo.confirmation = 4;
  add("COMMAND_LONG", repo);
  mav::CommandLong mode;
  mode.command = mav::kCmdDoSetMode;
  mode.param1 = mav::kModeFlagCustomModeEnabled;
  mode.param2 = mav::kPx4MainOffboard;
  mode.target_system = 3;
  mode.target_component = 1;
  add("COMMAND_LONG", mode);
  mav::CommandAck ack;
  ack.command = mav::kCmdDoReposition;
  ack.result = mav::kResultAccepted;
  add("COMMAND_ACK", ack);
  mav::CommandAck ack2;
  ack2.command = mav::kCmdDoSetMode;
  ack2.result = mav::kResultTemporarilyRejected;
  ack2.progress = 255;
  ack2.result_param2 = -123456;
  ack2.target_system = 3;
  ack2.target_component = 191;
  add("COMMAND_ACK", ack2);
  return s;
}

TEST_F(MavlinkInterop, NodeMavlinkAgreesOnCrcExtraAndLengths) {
  RunScript({"info", Path("info.json")});
  const json info = json::parse(std::ifstream(Path("info.json")));
  for (const auto& [name, m] : info.items()) {
    SCOPED_TRACE(name);
    const mav::MessageInfo* ours = mav::FindMessage(m["msgid"].get<uint32_t>());
    ASSERT_NE(ours, nullptr);
    EXPECT_EQ(ours->name, name);
    EXPECT_EQ(ours->crc_extra, m["crc_extra"].get<int>());
    EXPECT_EQ(ours->len, m["len"].get<int>());
    int base = 0;
    for (const auto& f : m["fields"])
      if (!f["extension"].get<bool>()) base = std::max(base, f["offset"].get<int>() + 1);
    EXPECT_GE(ours->base_len, base);
  }
  EXPECT_EQ(info.size(), 8u);
}

TEST_F(MavlinkInterop, OurFramesDecodeInNodeMavlink) {
  const auto samples = Samples();
  mav::Encoder enc(42, 191);
  // Start near the wrap so sequence numbers 250..255, 0.. go out.
  for (int i = 0; i < 250; ++i) {
    std::vector<uint8_t> sink;
    enc.Encode(mav::Heartbeat{}, &sink);
  }
  std::vector<uint8_t> bytes;
  for (const auto& s : samples) s.encode(enc, &bytes);
  // One corrupted frame at the end: node-mavlink must see a CRC error, not a packet.
  std::vector<uint8_t> bad;
  enc.Encode(mav::Heartbeat{}, &bad);
  bad[bad.size() - 1] ^= 0xA5;
  bytes.insert(bytes.end(), bad.begin(), bad.end());
  std::ofstream(Path("ours.hex")) << Hex(bytes) << "\n";
  RunScript({"decode", Path("ours.hex"), Path("ours.json")});
  const json out = json::parse(std::ifstream(Path("ours.json")));
  EXPECT_EQ(out["crc_errors"].get<int>(), 1);
  const auto& packets = out["packets"];
  ASSERT_EQ(packets.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    SCOPED_TRACE(samples[i].name + " #" + std::to_string(i));
    EXPECT_EQ(packets[i]["name"], samples[i].name);
    EXPECT_EQ(packets[i]["sysid"], 42);
    EXPECT_EQ(packets[i]["compid"], 191);
    EXPECT_EQ(packets[i]["seq"], (250 + i) % 256);
    // Floats travel as float32 and come back as the same doubles: compare exactly.
    EXPECT_EQ(packets[i]["fields"], samples[i].fields)
        << "node: " << packets[i]["fields"].dump() << "\nours: " << samples[i].fields.dump();
  }
}

TEST_F(MavlinkInterop, NodeMavlinkFramesDecodeInOurs) {
  const auto samples = Samples();
  json spec = {{"sysid", 3}, {"compid", 1}, {"messages", json::array()}};
  for (size_t i = 0; i < samples.size(); ++i)
    spec["messages"].push_back(
        {{"name", samples[i].name}, {"seq", (253 + i) % 256}, {"fields", samples[i].fields}});
  std::ofstream(Path("spec.json")) << spec.dump();
  RunScript({"encode", Path("spec.json"), Path("node.hex")});
  std::ifstream in(Path("node.hex"));
  std::string line;
  std::vector<uint8_t> all;
  mav::Parser parser;
  std::vector<mav::Frame> frames;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto bytes = FromHex(line);
    // Byte-for-byte identical to our own encoding of the same message (same truncation).
    mav::Encoder enc(3, 1);
    for (size_t k = 0; k < (253 + frames.size()) % 256; ++k) {
      std::vector<uint8_t> sink;
      enc.Encode(mav::Heartbeat{}, &sink);
    }
    std::vector<uint8_t> ours;
    samples[frames.size()].encode(enc, &ours);
    EXPECT_EQ(Hex(bytes), Hex(ours)) << samples[frames.size()].name;
    parser.Feed(bytes.data(), bytes.size(), [&](const mav::Frame& f) { frames.push_back(f); });
  }
  EXPECT_EQ(parser.stats().crc_errors, 0u);
  EXPECT_EQ(parser.stats().seq_gaps, 0u);
  ASSERT_EQ(frames.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    SCOPED_TRACE(samples[i].name + " #" + std::to_string(i));
    EXPECT_EQ(frames[i].msgid, samples[i].id);
    EXPECT_EQ(frames[i].sysid, 3);
    EXPECT_EQ(frames[i].compid, 1);
    EXPECT_EQ(frames[i].seq, (253 + i) % 256);
    EXPECT_EQ(FieldsOf(frames[i]), samples[i].fields);
  }
}

}  // namespace
}  // namespace meshsense::testing
