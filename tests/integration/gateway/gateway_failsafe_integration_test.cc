// A real meshsense-gateway process against a fake MAVLink autopilot in this test (UDP on
// loopback, system clock): setpoints streamed while a plan lasts, a loiter at the current
// position when it runs out, refused plans counted in ServiceHealth, a silent autopilot marking
// the service degraded while it keeps reconnecting, and the start-up timing-order check.

#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/autopilot/channel.h"
#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/protocol/geodetic.h"
#include "common/protocol/mavlink.h"
#include "tests/integration/gateway/sim_harness.h"
#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

namespace mav = protocol::mavlink;

/// A PX4-like autopilot on UDP: heartbeats and telemetry at 10 Hz to whoever talks to it,
/// acknowledges DO_SET_MODE (-> offboard) and DO_REPOSITION (-> loiter), records every frame.
class FakeAutopilot {
 public:
  explicit FakeAutopilot(uint8_t sysid) : sysid_(sysid), enc_(sysid, 1) {
    std::string err;
    fd_ = autopilot::BindUdp("127.0.0.1:0", &port_, &err);
    if (fd_ < 0) throw std::runtime_error(err);
    thread_ = std::thread([this] { Run(); });
  }
  ~FakeAutopilot() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  void set_alive(bool alive) { alive_ = alive; }
  /// Sends raw bytes to the gateway (once it has spoken); false before that.
  bool SendRaw(const std::vector<uint8_t>& bytes) {
    if (!have_peer_) return false;
    return sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&peer_),
                  sizeof peer_) == static_cast<ssize_t>(bytes.size());
  }
  std::vector<std::pair<double, mav::Frame>> Frames() {
    std::lock_guard<std::mutex> l(m_);
    return frames_;
  }
  size_t Count(uint32_t msgid, uint16_t command = 0) {
    size_t n = 0;
    for (const auto& [t, f] : Frames())
      if (f.msgid == msgid && (!command || f.As<mav::CommandLong>().command == command)) ++n;
    return n;
  }
  /// Position the fake reports (local frame, moving North at 18 m/s).
  protocol::LocalPoint Position(double t) const { return {18.0 * (t - t0_), 30.0, 100.0}; }

 private:
  void Send(std::vector<uint8_t>& out) {
    if (have_peer_ && !out.empty())
      sendto(fd_, out.data(), out.size(), 0, reinterpret_cast<sockaddr*>(&peer_), sizeof peer_);
    out.clear();
  }
  void Run() {
    uint8_t buf[2048];
    std::vector<uint8_t> out;
    double next = NowS();
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 10) > 0) {
        socklen_t len = sizeof peer_;
        const ssize_t n =
            recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&peer_), &len);
        if (n > 0) {
          have_peer_ = true;
          parser_.Feed(buf, static_cast<size_t>(n), [&](const mav::Frame& f) { On(f, &out); });
          Send(out);
        }
      }
      if (NowS() >= next && alive_) {
        next += 0.1;
        mav::Heartbeat hb;
        hb.type = mav::kMavTypeFixedWing;
        hb.autopilot = mav::kMavAutopilotPx4;
        hb.base_mode = mav::kModeFlagCustomModeEnabled | mav::kModeFlagSafetyArmed;
        hb.custom_mode = loiter_     ? mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoLoiter)
                         : offboard_ ? mav::Px4CustomMode(mav::kPx4MainOffboard)
                                     : mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoMission);
        hb.system_status = mav::kMavStateActive;
        enc_.Encode(hb, &out);
        const protocol::Geodetic g = frame_.ToGeodetic(Position(NowS()));
        mav::GlobalPositionInt gp;
        gp.lat = static_cast<int32_t>(std::lround(g.lat_deg * 1e7));
        gp.lon = static_cast<int32_t>(std::lround(g.lon_deg * 1e7));
        gp.relative_alt = 100000;
        enc_.Encode(gp, &out);
        mav::VfrHud hud;
        hud.airspeed = 18;
        enc_.Encode(hud, &out);
        Send(out);
      } else if (!alive_) {
        next = NowS();
      }
    }
  }
  void On(const mav::Frame& f, std::vector<uint8_t>* out) {
    {
      std::lock_guard<std::mutex> l(m_);
      frames_.emplace_back(NowS(), f);
    }
    if (f.msgid != mav::CommandLong::kId) return;
    const auto c = f.As<mav::CommandLong>();
    if (c.command == mav::kCmdDoSetMode) {
      offboard_ = true;
      loiter_ = false;
    }
    if (c.command == mav::kCmdDoReposition) loiter_ = true;
    mav::CommandAck ack;
    ack.command = c.command;
    ack.result = mav::kResultAccepted;
    enc_.Encode(ack, out);
  }

  uint8_t sysid_;
  int fd_ = -1, port_ = 0;
  mav::Encoder enc_;
  mav::Parser parser_;
  sockaddr_in peer_{};
  std::atomic<bool> have_peer_{false}, alive_{true}, stop_{false};
  bool offboard_ = false, loiter_ = false;
  protocol::LocalFrame frame_;
  double t0_ = NowS();
  std::mutex m_;
  std::vector<std::pair<double, mav::Frame>> frames_;
  std::thread thread_;
};

class GatewayProcess : public ::testing::Test {
 protected:
  GatewayProcess()
      : dir_(MakeTempDir("gwfs")),
        domain_(GatewayTestDomain()),
        participant_(Options(domain_)),
        plans_(participant_, dds::EndpointOptions::AsNode(1)),  // as aircraft 1's planner
        health_(participant_),
        health_waiter_(health_.data_condition()) {}
  ~GatewayProcess() override {
    if (gateway_ && gateway_->Running()) {
      gateway_->Signal(SIGTERM);
      gateway_->Wait(3);
    }
  }
  static dds::DdsOptions Options(uint32_t domain) {
    dds::DdsOptions o;
    o.domain_id = domain;
    return o;
  }
  std::string Config(const std::string& gateway_yaml) {
    const std::string path = dir_ + "/gateway.yaml";
    std::ofstream(path) << "node_id: 1\nhealth_period_s: 0.2\ndds:\n  domain_id: " << domain_
                        << "\ngateway:\n"
                        << gateway_yaml;
    return path;
  }
  void Start(const std::string& gateway_yaml) {
    gateway_ = std::make_unique<Process>(
        std::vector<std::string>{BinDir() + "/meshsense-gateway", "--config", Config(gateway_yaml)},
        std::map<std::string, std::string>{{"NOTIFY_SOCKET", notify_.path()}});
    ASSERT_TRUE(notify_.WaitFor("READY=1", 30)) << gateway_->Stderr();
  }
  /// Waits for a ServiceHealth of the gateway matching pred.
  template <class Pred>
  bool WaitHealth(Pred&& pred, double timeout_s, msg::ServiceHealth* out = nullptr) {
    const double deadline = NowS() + timeout_s;
    while (NowS() < deadline) {
      msg::ServiceHealth h;
      while (health_.Take(h)) {
        if (h.node_id() != 1 || h.service() != "gateway") continue;
        last_health_ = h;
        if (pred(h)) {
          if (out) *out = h;
          return true;
        }
      }
      health_waiter_.Wait(0.2);
    }
    return false;
  }
  static uint64_t CounterOf(const msg::ServiceHealth& h, const std::string& name) {
    for (const auto& c : h.counters())
      if (c.name() == name) return c.value();
    return 0;
  }

  std::string dir_;
  uint32_t domain_;
  dds::Participant participant_;
  dds::Writer<msg::Plan> plans_;
  dds::Reader<msg::ServiceHealth> health_;
  dds::Waiter health_waiter_;
  NotifySocket notify_;
  std::unique_ptr<Process> gateway_;
  msg::ServiceHealth last_health_;
};

TEST_F(GatewayProcess, PlanRunningOutCommandsLoiterAtTheCurrentPosition) {
  FakeAutopilot ap(1);
  Start("  autopilot: udp\n  udp: {local: \"127.0.0.1:0\", remote: \"" + ap.address() + "\"}\n");
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& h) { return CounterOf(h, "autopilot_heartbeats") > 0; }, 20))
      << gateway_->Stderr();
  const int64_t start = WallNowNs() + 500'000'000;
  plans_.Write(MakePlan(1, 1, start, 1.0, {0.1, -0.1}));
  const double plan_end_s = static_cast<double>(start) * 1e-9 + 2.0;
  // Wait (on ServiceHealth samples) until the loiter went out and was acknowledged.
  msg::ServiceHealth h;
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) { return CounterOf(s, "loiter_commands") > 0; }, 20, &h))
      << gateway_->Stderr();
  const auto frames = ap.Frames();
  // Setpoints at 10 Hz over the 2 s plan, none after its end.
  const double wall_minus_steady = static_cast<double>(WallNowNs()) * 1e-9 - NowS();
  int during = 0, after = 0;
  double loiter_at = 0;
  mav::CommandLong loiter;
  for (const auto& [t, f] : frames) {
    const double wall = t + wall_minus_steady;
    if (f.msgid == mav::SetAttitudeTarget::kId) (wall <= plan_end_s + 0.05 ? during : after)++;
    if (f.msgid == mav::CommandLong::kId &&
        f.As<mav::CommandLong>().command == mav::kCmdDoReposition && loiter_at == 0) {
      loiter_at = wall;
      loiter = f.As<mav::CommandLong>();
    }
  }
  std::printf(
      "[ measured ] %d setpoints over the 2 s plan, %d after; loiter %.3f s after its "
      "end\n",
      during, after, loiter_at - plan_end_s);
  EXPECT_NEAR(during, 20, 3);
  EXPECT_EQ(after, 0);
  EXPECT_GE(loiter_at - plan_end_s, -0.05);
  EXPECT_LE(loiter_at - plan_end_s, 0.25);
  // At the position the fake autopilot reported then (moving 18 m/s North; 10 Hz telemetry).
  protocol::LocalFrame frame;
  const protocol::LocalPoint c = frame.ToLocal({loiter.param5, loiter.param6, loiter.param7});
  const protocol::LocalPoint expected = ap.Position(loiter_at - wall_minus_steady);
  EXPECT_NEAR(c.x_m, expected.x_m, 18 * 0.25);
  EXPECT_NEAR(c.y_m, 30, 1.0);
  EXPECT_NEAR(c.z_m, 100, 0.5);
  EXPECT_EQ(loiter.param3, 80.0f) << "loiter_radius_m default";
  // Acknowledged at once: no retries.
  EXPECT_TRUE(WaitHealth([](const msg::ServiceHealth&) { return true; }, 2, &h));
  EXPECT_EQ(CounterOf(h, "loiter_commands"), 1u);
  EXPECT_GE(ap.Count(mav::CommandLong::kId, mav::kCmdDoSetMode), 1u) << "offboard requested";
}

TEST_F(GatewayProcess, NonFiniteAndOutOfLimitPlansAreRefusedAndCounted) {
  FakeAutopilot ap(1);
  Start("  autopilot: udp\n  udp: {local: \"127.0.0.1:0\", remote: \"" + ap.address() + "\"}\n");
  const int64_t start = WallNowNs() + 200'000'000;
  plans_.Write(MakePlan(1, 1, start, 1.0, {0.1, std::nan(""), 0.1}));
  msg::ServiceHealth h;
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) { return CounterOf(s, "plans_rejected") >= 1; }, 20, &h))
      << gateway_->Stderr();
  plans_.Write(MakePlan(1, 2, start, 1.0, {0.1, 1.0}));  // 57 deg/s: beyond the Tempest's 18
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) { return CounterOf(s, "plans_rejected") >= 2; }, 20, &h))
      << gateway_->Stderr();
  EXPECT_EQ(CounterOf(h, "setpoints_rejected"), 2u);
  EXPECT_EQ(CounterOf(h, "setpoints_sent"), 0u);
  EXPECT_EQ(ap.Count(mav::SetAttitudeTarget::kId), 0u);
  EXPECT_NE(gateway_->Stderr().find("plan_out_of_limits"), std::string::npos)
      << "logged once per kind";
}

TEST_F(GatewayProcess, SilentAutopilotDegradesAndTheGatewayKeepsReconnecting) {
  FakeAutopilot ap(1);
  ap.set_alive(false);
  Start("  autopilot: udp\n  udp: {local: \"127.0.0.1:0\", remote: \"" + ap.address() + "\"}\n");
  msg::ServiceHealth h;
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) {
        return s.state() == msg::STATE_DEGRADED && CounterOf(s, "reconnects") >= 2;
      },
      20, &h))
      << gateway_->Stderr();
  EXPECT_NE(std::string(h.detail()).find("autopilot silent"), std::string::npos) << h.detail();
  EXPECT_GE(h.uptime_s(), 3.0) << "three missed 1 Hz heartbeats first";
  // The autopilot comes back: healthy again.
  ap.set_alive(true);
  ASSERT_TRUE(
      WaitHealth([](const msg::ServiceHealth& s) { return s.state() == msg::STATE_OK; }, 20))
      << gateway_->Stderr();
}

TEST_F(GatewayProcess, AMissingSerialDeviceIsReopenedWhenItAppears) {
  const std::string link = dir_ + "/autopilot-tty";
  Start("  autopilot: serial\n  serial: {device: " + link + "}\n  reconnect_period_s: 0.2\n");
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) { return CounterOf(s, "connect_failures") >= 2; }, 20))
      << gateway_->Stderr();
  // The device appears (a pseudo-terminal, as the simulator makes): the gateway opens it and
  // its heartbeats come through.
  autopilot::Pty pty;
  std::string err;
  ASSERT_TRUE(autopilot::OpenPty(&pty, &err)) << err;
  ASSERT_TRUE(autopilot::ReplaceSymlink(pty.slave_path, link, &err)) << err;
  mav::Parser parser;
  int heartbeats = 0;
  const double deadline = NowS() + 20;
  uint8_t buf[512];
  while (heartbeats < 2 && NowS() < deadline) {
    pollfd p{pty.master, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const ssize_t n = read(pty.master, buf, sizeof buf);
    if (n > 0)
      parser.Feed(buf, static_cast<size_t>(n), [&](const mav::Frame& f) {
        if (f.msgid == mav::Heartbeat::kId) ++heartbeats;
      });
  }
  EXPECT_EQ(heartbeats, 2) << gateway_->Stderr();
  pty.Close();
}

std::vector<std::vector<uint8_t>> MavlinkCorpus() {
  std::vector<std::vector<uint8_t>> out;
  for (const auto& e : std::filesystem::directory_iterator(SourceDir() + "/tests/corpus/mavlink")) {
    if (e.path().extension() != ".hex") continue;
    std::ifstream in(e.path());
    std::string line, hex;
    std::vector<uint8_t> bytes;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '#') continue;
      std::istringstream is(line);
      while (is >> hex) bytes.push_back(static_cast<uint8_t>(std::stoul(hex, nullptr, 16)));
    }
    out.push_back(bytes);
  }
  return out;
}

TEST_F(GatewayProcess, MalformedMavlinkCorpusIsCountedNeverACrash) {
  FakeAutopilot ap(1);
  Start("  autopilot: udp\n  udp: {local: \"127.0.0.1:0\", remote: \"" + ap.address() + "\"}\n");
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& h) { return CounterOf(h, "autopilot_heartbeats") > 0; }, 20))
      << gateway_->Stderr();
  const auto corpus = MavlinkCorpus();
  ASSERT_GE(corpus.size(), 10u);
  // What the gateway's parser must count: the same datagrams through our parser. The fake
  // autopilot pauses meanwhile so that nothing interleaves (well within the 3 s heartbeat limit),
  // and each round waits until the gateway counted it (a burst could overflow a UDP buffer).
  ap.set_alive(false);
  msg::ServiceHealth h0;
  ASSERT_TRUE(WaitHealth([](const msg::ServiceHealth&) { return true; }, 5, &h0));
  mav::Parser reference;
  const int rounds = 5;
  for (int round = 0; round < rounds; ++round) {
    for (const auto& bytes : corpus) {
      ASSERT_TRUE(ap.SendRaw(bytes));
      reference.Feed(bytes.data(), bytes.size(), [](const mav::Frame&) {});
    }
    const uint64_t flags = reference.stats().bad_flags;
    ASSERT_TRUE(WaitHealth(
        [&](const msg::ServiceHealth& s) {
          return CounterOf(s, "mav_bad_flags") - CounterOf(h0, "mav_bad_flags") >= flags;
        },
        10))
        << "round " << round;
  }
  ap.set_alive(true);
  const auto& want = reference.stats();
  auto delta = [&](const msg::ServiceHealth& s, const char* k) {
    return CounterOf(s, k) - CounterOf(h0, k);
  };
  msg::ServiceHealth h;
  const bool counted = WaitHealth(
      [&](const msg::ServiceHealth& s) {
        return delta(s, "mav_crc_errors") >= want.crc_errors &&
               delta(s, "mav_bad_flags") >= want.bad_flags &&
               delta(s, "mav_bad_length") >= want.bad_length;
      },
      20, &h);
  std::printf(
      "[ measured ] corpus x5 through the gateway: crc_errors %llu (expected %llu), "
      "bad_length %llu (%llu), bad_flags %llu (%llu)\n",
      static_cast<unsigned long long>(delta(h, "mav_crc_errors")),
      static_cast<unsigned long long>(want.crc_errors),
      static_cast<unsigned long long>(delta(h, "mav_bad_length")),
      static_cast<unsigned long long>(want.bad_length),
      static_cast<unsigned long long>(delta(h, "mav_bad_flags")),
      static_cast<unsigned long long>(want.bad_flags));
  std::string all;
  for (const auto& c : last_health_.counters())
    all += std::string(c.name()) + "=" + std::to_string(c.value()) + " ";
  ASSERT_TRUE(counted) << all << gateway_->Stderr();
  EXPECT_GE(want.crc_errors, 5u * 10);
  EXPECT_EQ(delta(h, "mav_crc_errors"), want.crc_errors);
  EXPECT_EQ(delta(h, "mav_bad_flags"), want.bad_flags);
  EXPECT_EQ(delta(h, "mav_bad_length"), want.bad_length);
  EXPECT_TRUE(gateway_->Running());
  // Still listening: heartbeats keep counting, the service is healthy.
  const uint64_t before = CounterOf(h, "autopilot_heartbeats");
  EXPECT_TRUE(WaitHealth(
      [&](const msg::ServiceHealth& s) {
        return CounterOf(s, "autopilot_heartbeats") > before + 5 && s.state() == msg::STATE_OK;
      },
      20));
}

TEST_F(GatewayProcess, MalformedCanFramesAreCountedNeverACrash) {
  // The test is the autopilot on the simulator's seqpacket "bus".
  const std::string path = dir_ + "/can.sock";
  std::string err;
  const int listener = autopilot::ListenSeqpacket(path, &err);
  ASSERT_GE(listener, 0) << err;
  Start("  autopilot: can\n  can: {socket_path: " + path + "}\n");
  pollfd p{listener, POLLIN, 0};
  ASSERT_GT(poll(&p, 1, 10000), 0) << gateway_->Stderr();
  const int bus = accept(listener, nullptr, nullptr);
  ASSERT_GE(bus, 0);
  std::ifstream in(SourceDir() + "/tests/corpus/can/frames.txt");
  std::string line;
  int frames = 0, bad = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    protocol::can::CanFrame f;
    const std::string text = line.substr(0, line.find(' '));
    if (!protocol::can::FromText(text, &f)) continue;
    ASSERT_TRUE(autopilot::WriteCanFrame(bus, f));
    ++frames;
    // Not ok for the gateway: the corpus's bad frames, and the valid frames a companion sends
    // (messages 0x10 and up), which it must not take from the bus.
    if (line.find(" ok") == std::string::npos || (f.id >> 5) >= 0x10) ++bad;
  }
  const uint8_t junk[40] = {};
  ASSERT_EQ(send(bus, junk, 5, 0), 5);
  ASSERT_EQ(send(bus, junk, 40, 0), 40);
  // Then a good status frame: the autopilot is alive.
  ASSERT_TRUE(autopilot::WriteCanFrame(bus, protocol::can::Encode(protocol::can::ApStatus{}, 1)));
  msg::ServiceHealth h;
  ASSERT_TRUE(WaitHealth(
      [](const msg::ServiceHealth& s) {
        return CounterOf(s, "autopilot_heartbeats") >= 1 && CounterOf(s, "can_malformed") >= 2;
      },
      20, &h))
      << gateway_->Stderr();
  uint64_t counted = 0;
  for (const char* k : {"can_wrong_dlc", "can_out_of_range", "can_unknown_id", "can_extended_id",
                        "can_rtr", "can_filtered"})
    counted += CounterOf(h, k);
  std::printf(
      "[ measured ] %d corpus frames, %d not ok: %llu counted by kind, %llu malformed "
      "packets\n",
      frames, bad, static_cast<unsigned long long>(counted),
      static_cast<unsigned long long>(CounterOf(h, "can_malformed")));
  EXPECT_EQ(counted, static_cast<uint64_t>(bad)) << "every bad frame counted once";
  EXPECT_TRUE(gateway_->Running());
  close(bus);
  close(listener);
}

TEST_F(GatewayProcess, TimingOrderIsCheckedAtStartUp) {
  struct Case {
    std::string yaml, key;
  };
  for (const Case& c : std::vector<Case>{
           {"  plan_staleness_s: 12\n", "gateway.plan_staleness_s"},
           {"  autopilot_timeout_s: 9\n", "gateway.autopilot_timeout_s"},
           {"  command_rate_hz: 0.5\n", "gateway.command_rate_hz"},
       }) {
    SCOPED_TRACE(c.yaml);
    Process p({BinDir() + "/meshsense-gateway", "--config", Config(c.yaml)});
    auto rc = p.Wait(20);
    ASSERT_TRUE(rc.has_value());
    EXPECT_EQ(*rc, 2);
    const std::string err = p.Stderr();
    EXPECT_NE(err.find(c.key), std::string::npos) << err;
    EXPECT_NE(err.find("dead-man chain"), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  }
}

TEST_F(GatewayProcess, UnsupportedSerialBaudIsAConfigError) {
  // termios has no 100000 baud: refused at start-up (exit 2, one line naming the key), not opened
  // at whatever rate the device had (the gateway's own termios set-up once mapped it to B0).
  Process p({BinDir() + "/meshsense-gateway", "--config",
             Config("  autopilot: serial\n  serial:\n    device: /dev/null\n    baud: 100000\n")});
  auto rc = p.Wait(20);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  const std::string err = p.Stderr();
  EXPECT_NE(err.find("gateway.serial.baud"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
}  // namespace meshsense::testing
