// Closed loop between real meshsense-sim and meshsense-gateway processes over each autopilot
// transport: a constant turn-rate plan flies a circle of radius v / omega (within 2%), a plan that
// stops turns into a loiter within 1.5 s, a killed gateway leads to the autopilot's offboard-loss
// failsafe within 1.5 s. Assertions are on sim time (the truth log); synchronisation is on
// events (READY, SimClock and VehicleState samples, process exit).

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/integration/gateway/sim_harness.h"

namespace meshsense::testing {
namespace {

constexpr int64_t kSec = 1'000'000'000;

std::string OneAircraft(const std::string& protocol, const std::string& extra = "") {
  return "name: closed-loop\nseed: 3\naircraft:\n  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, "
         "psi_deg: 0, altitude_m: 100, autopilot: " +
         protocol + "}\nemitters:\n  - {id: 4, x_m: 200, y_m: 300}\n" + extra;
}

/// Waits until the gateway reports telemetry from the autopilot (the link is up).
void WaitForTelemetry(SimHarness& h) {
  ASSERT_TRUE(h.NextClockSample(20)) << "no SimClock" << h.Diagnostics();
  ASSERT_TRUE(h.WaitState([](const msg::VehicleState&) { return true; }, 30))
      << "no VehicleState from the gateway" << h.Diagnostics();
}

/// Publishes successive 10 s plans of constant turn rate, one per 5 s epoch, as the planner
/// would, until `epochs` plans went out; returns the first plan's start.
int64_t FlyEpochs(SimHarness& h, double omega, int epochs) {
  h.NextClockSample(5);
  const int64_t first = (h.SimNow() / kSec + 2) * kSec;
  for (int k = 0; k < epochs; ++k) {
    const int64_t start = first + k * 5 * kSec;
    // Publish each plan 2 s before its start (the planner plans ahead).
    EXPECT_TRUE(h.WaitSimTime(start - 2 * kSec, 60)) << "sim clock stalled";
    h.Publish(
        MakePlan(1, static_cast<uint32_t>(k + 1), start, 1.0, std::vector<double>(10, omega)));
  }
  return first;
}

void CircleOver(const std::string& protocol) {
  SimHarness h("circle-" + protocol);
  // Speed 5: fast, yet a gateway starved of the CPU for 100 ms (2 shared cores) still keeps
  // the 1 s offboard timeout (0.5 s of sim time).
  const double speed = 5, omega = 0.25, v = 18;
  const int epochs = 6;  // 30 s: more than one revolution (2 pi / 0.25 = 25.1 s)
  h.StartSim(OneAircraft(protocol), speed, 55);
  h.StartGateway(protocol);
  WaitForTelemetry(h);
  const int64_t first = FlyEpochs(h, omega, epochs);
  msg::VehicleState offboard;
  EXPECT_TRUE(h.WaitState(
      [](const msg::VehicleState& s) { return s.mode() == msg::MODE_OFFBOARD && s.plan_epoch(); },
      30, &offboard))
      << h.Diagnostics();
  auto rc = h.WaitSim(60);
  ASSERT_TRUE(rc.has_value()) << "sim did not finish" << h.Diagnostics();
  EXPECT_EQ(*rc, 0) << h.Diagnostics();

  const TruthLog truth = h.Truth();
  ASSERT_TRUE(truth.summary);
  // The circle: truth samples in offboard from 2 s after the first plan's start to the last
  // plan's 5 s mark.
  const int64_t from = first + 2 * kSec, to = first + (epochs - 1) * 5 * kSec + 5 * kSec;
  std::vector<std::pair<double, double>> pts;
  for (const auto& s : truth.states)
    if (s.t_ns >= from && s.t_ns <= to && s.mode == "offboard") pts.emplace_back(s.x, s.y);
  for (const auto& m : truth.modes)
    EXPECT_FALSE(m.t_ns >= first && m.t_ns <= to && m.to != "offboard")
        << "left offboard while flying the plans: " << m.to << " (" << m.why << ")";
  ASSERT_GT(pts.size(), 250u) << "offboard samples: " << pts.size() << h.Diagnostics();
  const Circle c = FitCircle(pts);
  const double expected = v / omega;
  std::printf(
      "[ measured ] %s: circle radius %.3f m (v/omega %.3f m, error %.3f%%), rms "
      "residual %.3f m, %zu samples\n",
      protocol.c_str(), c.r, expected, 100 * (c.r - expected) / expected, c.rms_residual,
      pts.size());
  EXPECT_NEAR(c.r, expected, 0.02 * expected);
  EXPECT_LT(c.rms_residual, 0.02 * expected);

  // The gateway's VehicleState agrees with the truth (geodetic round trip, protocol, stamping).
  const auto at = truth.At(offboard.stamp_ns());
  ASSERT_TRUE(at.has_value());
  const double err = std::hypot(offboard.x_m() - at->x, offboard.y_m() - at->y);
  std::printf("[ measured ] %s: VehicleState vs truth %.2f m\n", protocol.c_str(), err);
  EXPECT_LT(err, 5.0);
  EXPECT_NEAR(offboard.z_m(), 100, 0.2);
  EXPECT_NEAR(offboard.turn_rate_rps(), omega, 0.01);
  // After the last plan (no successor): the gateway's loiter, not the failsafe.
  bool loiter = false;
  for (const auto& m : truth.modes) {
    if (m.t_ns > to) {
      EXPECT_NE(m.to, "failsafe") << m.why;
      if (m.to == "loiter") loiter = true;
    }
  }
  EXPECT_TRUE(loiter);
}

TEST(ClosedLoop, ConstantTurnRateFliesCircleOverMavlinkSerial) { CircleOver("serial"); }
TEST(ClosedLoop, ConstantTurnRateFliesCircleOverMavlinkUdp) { CircleOver("udp"); }
TEST(ClosedLoop, ConstantTurnRateFliesCircleOverCan) { CircleOver("can"); }

void PlanStops(const std::string& protocol) {
  SimHarness h("stop-" + protocol);
  h.StartSim(OneAircraft(protocol), 5, 40);
  h.StartGateway(protocol);
  WaitForTelemetry(h);
  h.NextClockSample(5);
  const int64_t start = (h.SimNow() / kSec + 2) * kSec;
  h.Publish(MakePlan(1, 1, start, 1.0, {0.1, -0.1, 0.15, 0.15}));
  const int64_t end = start + 4 * kSec;
  EXPECT_TRUE(
      h.WaitState([](const msg::VehicleState& s) { return s.mode() == msg::MODE_LOITER; }, 40))
      << h.Diagnostics();
  auto rc = h.WaitSim(60);
  ASSERT_TRUE(rc.has_value()) << h.Diagnostics();
  const TruthLog truth = h.Truth();
  const ModeChange* offboard = nullptr;
  const ModeChange* loiter = nullptr;
  for (const auto& m : truth.modes) {
    if (m.to == "offboard" && !offboard) offboard = &m;
    if (m.to == "loiter" && m.from == "offboard" && !loiter) loiter = &m;
    EXPECT_NE(m.to, "failsafe") << "the gateway's loiter must come before the autopilot's";
  }
  ASSERT_NE(offboard, nullptr) << h.Diagnostics();
  ASSERT_NE(loiter, nullptr) << h.Diagnostics();
  EXPECT_LE(offboard->t_ns - start, kSec / 2) << "offboard engaged with the plan";
  const double after = static_cast<double>(loiter->t_ns - end) * 1e-9;
  std::printf(
      "[ measured ] %s: loiter %.3f s after the plan's end (offboard %.3f s after its "
      "start)\n",
      protocol.c_str(), after, static_cast<double>(offboard->t_ns - start) * 1e-9);
  EXPECT_GE(after, -0.05);
  EXPECT_LE(after, 1.5);
  // It loiters about where the plan ended.
  const auto at_end = truth.At(end);
  ASSERT_TRUE(at_end.has_value());
  const auto open = loiter->why.find('(');
  double cx = 0, cy = 0;
  ASSERT_EQ(std::sscanf(loiter->why.c_str() + open, "(%lf, %lf)", &cx, &cy), 2) << loiter->why;
  EXPECT_LT(std::hypot(cx - at_end->x, cy - at_end->y), 18 * 0.3) << loiter->why;
}

TEST(ClosedLoop, PlanThatStopsTurnsIntoLoiterOverMavlinkSerial) { PlanStops("serial"); }
TEST(ClosedLoop, PlanThatStopsTurnsIntoLoiterOverCan) { PlanStops("can"); }

void KilledGateway(const std::string& protocol) {
  SimHarness h("kill-" + protocol);
  h.StartSim(OneAircraft(protocol), 5, 40);
  h.StartGateway(protocol);
  WaitForTelemetry(h);
  h.NextClockSample(5);
  const int64_t start = (h.SimNow() / kSec + 1) * kSec;
  h.Publish(MakePlan(1, 1, start, 1.0, std::vector<double>(10, 0.05)));
  ASSERT_TRUE(
      h.WaitState([](const msg::VehicleState& s) { return s.mode() == msg::MODE_OFFBOARD; }, 30))
      << h.Diagnostics();
  ASSERT_TRUE(h.WaitSimTime(start + 3 * kSec, 30));
  h.NextClockSample(2);
  const int64_t killed = h.SimNow();
  h.KillGateway();
  auto rc = h.WaitSim(60);
  ASSERT_TRUE(rc.has_value()) << h.Diagnostics();
  const TruthLog truth = h.Truth();
  const ModeChange* failsafe = nullptr;
  for (const auto& m : truth.modes)
    if (m.to == "failsafe" && !failsafe) failsafe = &m;
  ASSERT_NE(failsafe, nullptr) << h.Diagnostics();
  EXPECT_EQ(failsafe->from, "offboard");
  const double after_kill = static_cast<double>(failsafe->t_ns - killed) * 1e-9;
  const double after_last = static_cast<double>(failsafe->t_ns - failsafe->last_setpoint_ns) * 1e-9;
  std::printf("[ measured ] %s: failsafe %.3f s after the kill, %.3f s after the last setpoint\n",
              protocol.c_str(), after_kill, after_last);
  EXPECT_LE(after_kill, 1.5);
  EXPECT_GT(after_kill, 0.0);
  EXPECT_GT(after_last, 1.0);
  EXPECT_LE(after_last, 1.0 + 0.011) << "COM_OF_LOSS_T 1 s, detected within a physics step";
  // Then it orbits where it was (the last state is in failsafe, near the failsafe point).
  ASSERT_FALSE(truth.states.empty());
  EXPECT_EQ(truth.states.back().mode, "failsafe");
}

TEST(ClosedLoop, KilledGatewayLeadsToAutopilotFailsafeOverMavlinkUdp) { KilledGateway("udp"); }
TEST(ClosedLoop, KilledGatewayLeadsToAutopilotFailsafeOverCan) { KilledGateway("can"); }

// ---- the simulator process on its own --------------------------------------------------------

TEST(SimProcess, ReceiverPtyCarriesLinesAtTheBeaconRateAndSimClockRunsAtSpeed) {
  SimHarness h("simproc");
  const double duration = 20, speed = 4;
  h.StartSim(
      OneAircraft("serial", "  - {id: 9, x_m: 100, y_m: -100, wifi_mac: \"02:00:00:00:00:09\"}\n"),
      speed, duration);
  // The receiver: read the pty the sim links at <run dir>/aircraft-1-receiver, as ingest does.
  const std::string rx = h.run_dir + "/aircraft-1-receiver";
  ASSERT_TRUE(std::filesystem::is_symlink(rx));
  ASSERT_TRUE(std::filesystem::exists(h.run_dir + "/endpoints.json"));
  FILE* f = std::fopen(rx.c_str(), "r");
  ASSERT_NE(f, nullptr);
  int lines433 = 0, wifi = 0;
  char buf[256];
  while (lines433 + wifi < 100 && std::fgets(buf, sizeof buf, f)) {
    const std::string line = buf;
    ASSERT_GE(line.size(), 2u);
    EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
    if (line.rfind("4,", 0) == 0) {
      ++lines433;
      const int byte = std::stoi(line.substr(2));
      EXPECT_GE(byte, 0);
      EXPECT_LE(byte, 255);
    } else if (line.rfind("02:00:00:00:00:09,", 0) == 0) {
      ++wifi;
      EXPECT_LT(std::stoi(line.substr(18)), 0) << "dBm";
    } else {
      ADD_FAILURE() << "unexpected line " << line;
    }
  }
  std::fclose(f);
  EXPECT_NEAR(lines433, wifi, 6) << "both emitters at 5 Hz";
  // The clock: sim time against wall time over a few samples.
  ASSERT_TRUE(h.NextClockSample(10));
  const double wall0 = NowS();
  const int64_t sim0 = h.SimNow();
  ASSERT_TRUE(h.WaitSimTime(sim0 + 4 * kSec, 10));
  const double rate = static_cast<double>(h.SimNow() - sim0) * 1e-9 / (NowS() - wall0);
  auto rc = h.WaitSim(30);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << h.Diagnostics();
  const TruthLog truth = h.Truth();
  ASSERT_TRUE(truth.summary);
  std::printf("[ measured ] sim clock speed %.2f (asked %.0f); %llu receiver lines in %.0f s\n",
              rate, speed, static_cast<unsigned long long>(truth.receiver_lines), duration);
  EXPECT_NEAR(rate, speed, 0.5);
  EXPECT_NEAR(static_cast<double>(truth.receiver_lines), 2 * 5 * duration, 3);
}

TEST(SimProcess, AReceiverOpenedLateGetsFreshLinesNotABacklog) {
  SimHarness h("simlate");
  const double speed = 5;
  h.StartSim(OneAircraft("serial", "  - {id: 9, x_m: 100, y_m: -100}\n"), speed, 60);
  ASSERT_TRUE(h.NextClockSample(10));
  // 30 s of sim time with nobody reading: 300 lines produced.
  ASSERT_TRUE(h.WaitSimTime(h.SimNow() + 30 * kSec, 30));
  const int fd = open((h.run_dir + "/aircraft-1-receiver").c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  std::string waiting;
  char buf[4096];
  ssize_t n;
  while ((n = read(fd, buf, sizeof buf)) > 0) waiting.append(buf, static_cast<size_t>(n));
  close(fd);
  const auto lines = std::count(waiting.begin(), waiting.end(), '\n');
  std::printf("[ measured ] %ld lines waiting for a late reader (of ~300 produced)\n",
              static_cast<long>(lines));
  // At most about two wall seconds' worth (2 s x 5 x 10 lines/s), never the whole backlog.
  EXPECT_LE(lines, 120);
}

TEST(SimProcess, SigtermStopsWithinTwoSeconds) {
  SimHarness h("simterm");
  h.StartSim(OneAircraft("can"), 1, 600);
  ASSERT_TRUE(h.NextClockSample(10));
  h.sim->Signal(SIGTERM);
  const double t0 = NowS();
  auto rc = h.sim->Wait(2.0);
  ASSERT_TRUE(rc.has_value()) << "still running 2 s after SIGTERM";
  EXPECT_EQ(*rc, 0);
  EXPECT_LT(NowS() - t0, 2.0);
  EXPECT_TRUE(h.Truth().summary) << "the truth log is complete";
}

TEST(SimProcess, BadScenarioExitsTwoNamingFileAndKey) {
  const std::string dir = MakeTempDir("badscen");
  const std::string path = dir + "/bad.yaml";
  std::ofstream(path) << "aircraft:\n  - {id: 1, autopilot: spi}\n";
  Process p({BinDir() + "/meshsense-sim", "--scenario", path, "--run-dir", dir + "/run"});
  auto rc = p.Wait(20);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(p.Stderr().find(path), std::string::npos) << p.Stderr();
  EXPECT_NE(p.Stderr().find("aircraft[0].autopilot"), std::string::npos) << p.Stderr();
}

}  // namespace
}  // namespace meshsense::testing
