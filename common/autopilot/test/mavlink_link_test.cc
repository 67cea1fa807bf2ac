// The MAVLink AutopilotLink over its real transports (a pseudo-terminal and UDP on loopback)
// against a raw MAVLink peer built from the codec.

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>

#include <gtest/gtest.h>

#include "common/autopilot/autopilot_link.h"
#include "common/autopilot/channel.h"

namespace meshsense::autopilot {
namespace {

namespace mav = protocol::mavlink;

bool WaitReadable(int fd, int ms = 1000) {
  pollfd p{fd, POLLIN, 0};
  return poll(&p, 1, ms) > 0;
}

/// Collects events until `n` arrived or a timeout.
std::vector<ApEvent> ReceiveN(AutopilotLink& link, size_t n) {
  std::vector<ApEvent> ev;
  for (int i = 0; i < 50 && ev.size() < n; ++i) {
    if (!WaitReadable(link.fd(), 100)) continue;
    EXPECT_TRUE(link.Receive(&ev));
  }
  return ev;
}

/// Autopilot telemetry of one instant as a PX4 would send it.
std::vector<uint8_t> Telemetry(mav::Encoder& enc, const protocol::LocalFrame& frame) {
  std::vector<uint8_t> out;
  mav::Heartbeat hb;
  hb.type = mav::kMavTypeFixedWing;
  hb.autopilot = mav::kMavAutopilotPx4;
  hb.base_mode = mav::kModeFlagCustomModeEnabled | mav::kModeFlagSafetyArmed;
  hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainOffboard);
  hb.system_status = mav::kMavStateActive;
  enc.Encode(hb, &out);
  const protocol::Geodetic g = frame.ToGeodetic({300, 400, 100});
  mav::GlobalPositionInt gp;
  gp.lat = static_cast<int32_t>(std::lround(g.lat_deg * 1e7));
  gp.lon = static_cast<int32_t>(std::lround(g.lon_deg * 1e7));
  gp.alt = static_cast<int32_t>(std::lround(g.alt_m * 1e3));
  gp.relative_alt = 100000;
  enc.Encode(gp, &out);
  mav::Attitude at;
  const double roll = 0.3, omega = 0.2;
  at.roll = static_cast<float>(roll);
  at.yaw = 1.0f;
  at.pitchspeed = static_cast<float>(omega * std::sin(roll));
  at.yawspeed = static_cast<float>(omega * std::cos(roll));
  enc.Encode(at, &out);
  mav::VfrHud hud;
  hud.airspeed = 18;
  hud.groundspeed = 16;
  enc.Encode(hud, &out);
  mav::CommandAck ack;
  ack.command = mav::kCmdDoReposition;
  ack.result = mav::kResultAccepted;
  enc.Encode(ack, &out);
  return out;
}

void CheckTelemetry(const std::vector<ApEvent>& ev) {
  ASSERT_EQ(ev.size(), 5u);
  EXPECT_EQ(std::get<ApHeartbeat>(ev[0]).mode, ApMode::kOffboard);
  EXPECT_TRUE(std::get<ApHeartbeat>(ev[0]).armed);
  const auto& p = std::get<ApPosition>(ev[1]).p;
  EXPECT_NEAR(p.x_m, 300, 0.02);
  EXPECT_NEAR(p.y_m, 400, 0.02);
  EXPECT_NEAR(p.z_m, 100, 1e-6);
  const auto& a = std::get<ApAttitude>(ev[2]);
  EXPECT_NEAR(a.turn_rate_rps, 0.2, 1e-6) << "heading rate from body rates";
  EXPECT_NEAR(a.yaw_rad, 1.0, 1e-6);
  EXPECT_NEAR(std::get<ApSpeed>(ev[3]).airspeed_mps, 18, 1e-6);
  EXPECT_EQ(std::get<ApAck>(ev[4]).command, ApCommand::kLoiter);
  EXPECT_TRUE(std::get<ApAck>(ev[4]).accepted);
}

std::vector<mav::Frame> ReadFrames(int fd, mav::Parser& parser, size_t n) {
  std::vector<mav::Frame> frames;
  uint8_t buf[1024];
  for (int i = 0; i < 50 && frames.size() < n; ++i) {
    if (!WaitReadable(fd, 100)) continue;
    const ssize_t r = read(fd, buf, sizeof buf);
    if (r > 0)
      parser.Feed(buf, static_cast<size_t>(r), [&](const mav::Frame& f) { frames.push_back(f); });
  }
  return frames;
}

void CheckCommands(const std::vector<mav::Frame>& frames, const protocol::LocalFrame& frame) {
  ASSERT_EQ(frames.size(), 4u);
  for (const auto& f : frames) {
    EXPECT_EQ(f.sysid, 4);
    EXPECT_EQ(f.compid, 191);
  }
  const auto hb = frames[0].As<mav::Heartbeat>();
  EXPECT_EQ(hb.type, mav::kMavTypeOnboardController);
  const auto sat = frames[1].As<mav::SetAttitudeTarget>();
  EXPECT_EQ(sat.target_system, 4);
  double roll, pitch, yaw;
  mav::EulerFromQuaternion(sat.q, &roll, &pitch, &yaw);
  EXPECT_NEAR(roll, -0.35, 1e-6);
  EXPECT_NEAR(yaw, 2.0, 1e-6);
  const auto repo = frames[2].As<mav::CommandLong>();
  EXPECT_EQ(repo.command, mav::kCmdDoReposition);
  EXPECT_EQ(repo.param3, 80.0f);
  EXPECT_EQ(repo.param4, 0.0f) << "clockwise";
  const protocol::LocalPoint c = frame.ToLocal({repo.param5, repo.param6, repo.param7});
  EXPECT_NEAR(c.x_m, -500, 1.0) << "float32 degrees: about half a metre";
  EXPECT_NEAR(c.y_m, 250, 1.0);
  EXPECT_NEAR(c.z_m, 110, 0.01);
  const auto mode = frames[3].As<mav::CommandLong>();
  EXPECT_EQ(mode.command, mav::kCmdDoSetMode);
  EXPECT_EQ(mode.param2, static_cast<float>(mav::kPx4MainOffboard));
}

void SendCommands(AutopilotLink& link) {
  EXPECT_TRUE(link.SendHeartbeat(GatewayActivity::kFlyingPlan, 3));
  EXPECT_TRUE(link.SendSetpoint({-0.2, -0.35, 18, 2.0}));
  EXPECT_TRUE(link.SendLoiter({{-500, 250, 110}, 80, true}));
  EXPECT_TRUE(link.SendOffboard());
}

MavlinkLinkOptions Options() {
  MavlinkLinkOptions o;
  o.system_id = 4;
  o.target_system = 4;
  return o;
}

TEST(MavlinkLink, OverAPseudoTerminal) {
  Pty pty;
  std::string err;
  ASSERT_TRUE(OpenPty(&pty, &err)) << err;
  protocol::LocalFrame frame;
  auto link = MakeMavlinkLink(MakeSerialChannel(pty.slave_path, 57600), Options(), frame);
  ASSERT_TRUE(link->Connect(&err)) << err;
  mav::Encoder ap(4, 1);
  auto bytes = Telemetry(ap, frame);
  // Garbage in front and a foreign system's heartbeat: skipped and counted.
  std::vector<uint8_t> noise = {0x00, 0xFD, 0x03, 0x55, 0xAA};
  mav::Encoder other(9, 1);
  other.Encode(mav::Heartbeat{}, &noise);
  bytes.insert(bytes.begin(), noise.begin(), noise.end());
  ASSERT_EQ(write(pty.master, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  CheckTelemetry(ReceiveN(*link, 5));
  bool foreign = false;
  for (const auto& [k, v] : link->Counters())
    if (k == "mav_foreign_frames" && v == 1) foreign = true;
  EXPECT_TRUE(foreign);
  SendCommands(*link);
  mav::Parser parser;
  CheckCommands(ReadFrames(pty.master, parser, 4), frame);
  // Re-open (what the gateway does after three silent heartbeats) and keep talking.
  link->Disconnect();
  ASSERT_TRUE(link->Connect(&err)) << err;
  SendCommands(*link);
  mav::Parser parser2;
  CheckCommands(ReadFrames(pty.master, parser2, 4), frame);
  pty.Close();
}

TEST(MavlinkLink, OverUdpOnLoopback) {
  std::string err;
  int ap_port = 0;
  const int ap = BindUdp("127.0.0.1:0", &ap_port, &err);
  ASSERT_GE(ap, 0) << err;
  protocol::LocalFrame frame;
  auto link = MakeMavlinkLink(MakeUdpChannel("127.0.0.1:0", "127.0.0.1:" + std::to_string(ap_port)),
                              Options(), frame);
  ASSERT_TRUE(link->Connect(&err)) << err;
  SendCommands(*link);
  mav::Parser parser;
  sockaddr_in from{};
  socklen_t len = sizeof from;
  std::vector<mav::Frame> frames;
  uint8_t buf[1024];
  for (int i = 0; i < 20 && frames.size() < 4; ++i) {
    if (!WaitReadable(ap, 100)) continue;
    const ssize_t r = recvfrom(ap, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    ASSERT_GT(r, 0);
    parser.Feed(buf, static_cast<size_t>(r), [&](const mav::Frame& f) { frames.push_back(f); });
  }
  CheckCommands(frames, frame);
  // Reply to the gateway's address, as an autopilot that learnt it from the first packet.
  mav::Encoder enc(4, 1);
  const auto bytes = Telemetry(enc, frame);
  ASSERT_EQ(sendto(ap, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&from), len),
            static_cast<ssize_t>(bytes.size()));
  CheckTelemetry(ReceiveN(*link, 5));
  close(ap);
}

uint64_t CounterOf(const AutopilotLink& link, const std::string& name) {
  for (const auto& [k, v] : link.Counters())
    if (k == name) return v;
  ADD_FAILURE() << "no counter " << name;
  return 0;
}

/// Sends a datagram from `fd` to the link's own UDP address.
void SendTo(int fd, const AutopilotLink& link, const std::vector<uint8_t>& bytes) {
  sockaddr_in to{};
  socklen_t len = sizeof to;
  ASSERT_EQ(getsockname(link.fd(), reinterpret_cast<sockaddr*>(&to), &len), 0);
  ASSERT_EQ(sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), len),
            static_cast<ssize_t>(bytes.size()));
}

/// Frames waiting on a UDP socket now (loopback delivers within sendto, so nothing is in flight).
size_t FramesWaiting(int fd) {
  mav::Parser parser;
  size_t frames = 0;
  uint8_t buf[2048];
  ssize_t r;
  while ((r = recv(fd, buf, sizeof buf, MSG_DONTWAIT)) > 0)
    parser.Feed(buf, static_cast<size_t>(r), [&](const mav::Frame&) { ++frames; });
  return frames;
}

// With no fixed udp.remote the link answers the autopilot it learnt, and only a valid frame from
// the configured system and component teaches it: a garbage datagram or another system's frame
// from another local socket does not redirect its setpoints and commands.
TEST(MavlinkLink, UdpFollowsOnlyTheConfiguredAutopilot) {
  std::string err;
  int port = 0;
  const int ap = BindUdp("127.0.0.1:0", &port, &err);
  const int intruder = BindUdp("127.0.0.1:0", &port, &err);
  const int restarted = BindUdp("127.0.0.1:0", &port, &err);
  ASSERT_GE(ap, 0) << err;
  ASSERT_GE(intruder, 0) << err;
  ASSERT_GE(restarted, 0) << err;
  protocol::LocalFrame frame;
  auto link = MakeMavlinkLink(MakeUdpChannel("127.0.0.1:0", ""), Options(), frame);
  ASSERT_TRUE(link->Connect(&err)) << err;
  EXPECT_FALSE(link->SendHeartbeat(GatewayActivity::kIdle, 0)) << "no peer yet";

  // A stranger speaks first: garbage, then valid frames of another system and of another
  // component of our vehicle. None is followed.
  mav::Encoder other_system(9, 1), other_component(4, 2), autopilot(4, 1);
  std::vector<uint8_t> foreign, camera;
  other_system.Encode(mav::Heartbeat{}, &foreign);
  other_component.Encode(mav::Heartbeat{}, &camera);
  for (const auto& d : {std::vector<uint8_t>{0xFD, 0x09, 0x00, 0x55, 0xAA, 0x01}, foreign, camera})
    SendTo(intruder, *link, d);
  std::vector<ApEvent> ev;
  for (int i = 0; i < 50 && CounterOf(*link, "mav_udp_rejected") < 3; ++i) {
    if (WaitReadable(link->fd(), 100)) {
      ASSERT_TRUE(link->Receive(&ev));
    }
  }
  EXPECT_EQ(CounterOf(*link, "mav_udp_rejected"), 3u);
  EXPECT_TRUE(ev.empty());
  EXPECT_FALSE(link->SendHeartbeat(GatewayActivity::kIdle, 0)) << "still no peer";
  EXPECT_EQ(FramesWaiting(intruder), 0u);

  // The autopilot's telemetry makes it the peer.
  SendTo(ap, *link, Telemetry(autopilot, frame));
  CheckTelemetry(ReceiveN(*link, 5));
  SendCommands(*link);
  EXPECT_EQ(FramesWaiting(ap), 4u);
  EXPECT_EQ(CounterOf(*link, "mav_udp_peer_changes"), 1u);

  // One garbage datagram from another local socket: commands still go to the autopilot.
  SendTo(intruder, *link, {0x00, 0xFD, 0x03, 0x55, 0xAA});
  ASSERT_TRUE(WaitReadable(link->fd()));
  ev.clear();
  ASSERT_TRUE(link->Receive(&ev));
  EXPECT_TRUE(ev.empty());
  EXPECT_EQ(CounterOf(*link, "mav_udp_rejected"), 4u);
  SendCommands(*link);
  EXPECT_EQ(FramesWaiting(ap), 4u);
  EXPECT_EQ(FramesWaiting(intruder), 0u);

  // The autopilot restarted on another port: its valid frames move the link there.
  SendTo(restarted, *link, Telemetry(autopilot, frame));
  CheckTelemetry(ReceiveN(*link, 5));
  SendCommands(*link);
  EXPECT_EQ(FramesWaiting(restarted), 4u);
  EXPECT_EQ(FramesWaiting(ap), 0u);
  EXPECT_EQ(CounterOf(*link, "mav_udp_peer_changes"), 2u);
  EXPECT_EQ(CounterOf(*link, "mav_udp_rejected"), 4u);
  for (int fd : {ap, intruder, restarted}) close(fd);
}

TEST(MavlinkLink, ModesFromPx4Heartbeats) {
  mav::Heartbeat hb;
  hb.autopilot = mav::kMavAutopilotPx4;
  hb.base_mode = mav::kModeFlagCustomModeEnabled;
  hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoLoiter);
  hb.system_status = mav::kMavStateActive;
  EXPECT_EQ(ModeFromHeartbeat(hb), ApMode::kLoiter);
  hb.system_status = mav::kMavStateCritical;
  EXPECT_EQ(ModeFromHeartbeat(hb), ApMode::kFailsafe);
  hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoMission);
  EXPECT_EQ(ModeFromHeartbeat(hb), ApMode::kUnknown);
  hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainStabilized);
  EXPECT_EQ(ModeFromHeartbeat(hb), ApMode::kManual);
  hb.autopilot = 3;  // ArduPilot: its custom modes are not decoded
  EXPECT_EQ(ModeFromHeartbeat(hb), ApMode::kUnknown);
}

}  // namespace
}  // namespace meshsense::autopilot
