// The simulated world: receiver lines (format, eq. 4.1 quantisation, noise, listening radius,
// beacon rate, determinism) and the scenario format.

#include "services/sim/world.h"

#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "common/models/rssi.h"

namespace meshsense::sim {
namespace {

constexpr int64_t kT0 = 1'700'000'000LL * 1'000'000'000LL;

Scenario OneAircraft(double x, double y, double alt) {
  Scenario s = Scenario::FromConfig(Config::Empty());
  s.aircraft[0].x_m = x;
  s.aircraft[0].y_m = y;
  s.aircraft[0].altitude_m = alt;
  s.aircraft[0].initial_mode = ApState::kLoiter;  // stays near its start
  EmitterSpec e;
  e.id = 42;
  s.emitters.push_back(e);
  return s;
}

TEST(SimWorld, ReceiverLinesAreThe433MHzFormatAtTheBeaconRate) {
  Scenario s = OneAircraft(300, 400, 100);  // 509.9 m from the emitter
  World w(s, kT0);
  std::vector<ReceiverLine> lines;
  while (w.elapsed_s() < 60) {
    w.Step();
    for (auto& l : w.TakeReceiverLines(0)) lines.push_back(l);
  }
  EXPECT_NEAR(static_cast<double>(lines.size()), 300, 1) << "5 Hz for 60 s";
  for (const auto& l : lines) {
    ASSERT_EQ(l.text.substr(0, 3), "42,") << l.text;
    ASSERT_EQ(l.text.substr(l.text.size() - 2), "\r\n");
    const int byte = std::stoi(l.text.substr(3));
    ASSERT_GE(byte, 0);
    ASSERT_LE(byte, 255);
  }
}

TEST(SimWorld, RssiIsTheTruthThroughEquation41WithGaussianNoise) {
  // Stationary geometry (loiter radius small against the range): compare the mean byte with the
  // prediction, and the spread with sigma / 0.51 (quantisation adds 1/12 byte^2).
  Scenario s = OneAircraft(0, 0, 100);
  s.emitters[0].x_m = 600;
  World w(s, kT0);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int i = 0; i < 20000; ++i) {
    double dbm;
    const std::string line = w.Beacon(s.emitters[0], 0, &dbm);
    ASSERT_FALSE(line.empty());
    const double b = std::stoi(line.substr(line.find(',') + 1));
    sum += b;
    sum2 += b * b;
    ++n;
  }
  const double r = std::hypot(600.0, 100.0);
  const double predicted = (11.5 - 35 * std::log10(r) + 123.1) / 0.51;
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, predicted, 0.1);  // 20000 samples: standard error 0.04 byte
  EXPECT_NEAR(sd, std::sqrt(std::pow(2.9 / 0.51, 2) + 1.0 / 12), 0.15);
}

TEST(SimWorld, NothingIsHeardBeyondTheListeningRadius) {
  Scenario s = OneAircraft(0, 0, 100);
  s.emitters[0].x_m = 795;  // 3-D range 801 m
  World w(s, kT0);
  EXPECT_TRUE(w.Beacon(s.emitters[0], 0).empty());
  s.emitters[0].x_m = 790;  // 796 m
  World w2(s, kT0);
  EXPECT_FALSE(w2.Beacon(s.emitters[0], 0).empty());
}

TEST(SimWorld, WifiEmittersPrintMacAndDbm) {
  Scenario s = OneAircraft(0, 0, 100);
  s.emitters[0].wifi_mac = "02:00:00:00:00:07";
  s.sigma_db = 0;
  World w(s, kT0);
  const std::string line = w.Beacon(s.emitters[0], 0);
  EXPECT_EQ(line, "02:00:00:00:00:07," +
                      std::to_string(static_cast<int>(std::lround(11.5 - 35 * 2.0))) + "\r\n");
}

TEST(SimWorld, SameSeedSameLinesOtherSeedOtherLines) {
  auto run = [](uint64_t seed) {
    Scenario s = OneAircraft(200, 100, 100);
    s.seed = seed;
    World w(s, kT0);
    std::string all;
    for (int i = 0; i < 1000; ++i) {
      w.Step();
      for (const auto& l : w.TakeReceiverLines(0)) all += l.text;
    }
    return all;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(SimWorld, AircraftFlyTheirAutopilots) {
  Scenario s = OneAircraft(0, 0, 100);
  s.aircraft[0].initial_mode = ApState::kCruise;
  s.aircraft[0].psi_rad = M_PI / 2;  // East
  World w(s, kT0);
  while (w.elapsed_s() < 10 - 1e-9) w.Step();
  EXPECT_NEAR(w.autopilot(0).pose().y_m, 180, 1e-6);
  EXPECT_NEAR(w.autopilot(0).pose().x_m, 0, 1e-6);
  EXPECT_EQ(w.now_ns(), kT0 + 10'000'000'000LL);
}

// ---- scenario format -------------------------------------------------------------------------

TEST(ScenarioFormat, EveryKeyHasADefault) {
  const Scenario s = Scenario::FromConfig(Config::Empty());
  ASSERT_EQ(s.aircraft.size(), 1u);
  EXPECT_EQ(s.aircraft[0].autopilot, "serial");
  EXPECT_EQ(s.listen_radius_m, 800);
  EXPECT_EQ(s.sigma_db, 2.9);
  EXPECT_EQ(s.link.center_m, 461);
  EXPECT_EQ(s.autopilot.offboard_timeout_s, 1.0);
}

TEST(ScenarioFormat, ReadsEverySection) {
  const Config c = Config::FromString(R"(
name: t
duration_s: 90
seed: 11
origin: {lat_deg: 47.4, lon_deg: 8.5, alt_m: 400}
base: {x_m: 10, y_m: -5, z_m: 3}
noise: {sigma_db: 1.5}
receiver: {listen_radius_m: 700}
link: {model: disc, radius_m: 350}
physics: {dt_s: 0.02, telemetry_hz: 25, truth_hz: 5}
autopilot: {offboard_timeout_s: 0.5, loiter_radius_m: 70, roll_time_constant_s: 0.3}
emitters:
  - {id: 3, x_m: 100, y_m: 200, kappa: 10.6, alpha: 3.48, beacon_hz: 2}
  - {id: 9, x_m: -50, y_m: 20, wifi_mac: "02:00:00:00:00:09"}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 90, altitude_m: 100, autopilot: udp,
     udp_port: 14581, priority: 2}
  - {id: 2, airframe: skywalker-x8, altitude_m: 120, autopilot: can, priority: 1,
     initial_mode: loiter}
mission: {anything: goes}
)",
                                      "t.yaml");
  const Scenario s = Scenario::FromConfig(c);
  c.Finish();
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.seed, 11u);
  EXPECT_EQ(s.origin.lat_deg, 47.4);
  EXPECT_EQ(s.base.z(), 3);
  EXPECT_EQ(s.link.kind, models::LinkModel::Kind::kDisc);
  EXPECT_EQ(s.link.disc_radius_m, 350);
  EXPECT_EQ(s.physics_dt_s, 0.02);
  EXPECT_EQ(s.autopilot.roll_time_constant_s, 0.3);
  ASSERT_EQ(s.emitters.size(), 2u);
  EXPECT_EQ(s.emitters[0].beacon_hz, 2);
  EXPECT_EQ(s.emitters[1].wifi_mac, "02:00:00:00:00:09");
  ASSERT_EQ(s.aircraft.size(), 2u);
  EXPECT_NEAR(s.aircraft[0].psi_rad, M_PI / 2, 1e-12);
  EXPECT_EQ(s.aircraft[0].udp_port, 14581);
  EXPECT_EQ(s.aircraft[1].airframe.name, "skywalker-x8");
  EXPECT_EQ(s.aircraft[1].initial_mode, ApState::kLoiter);
}

TEST(ScenarioFormat, ErrorsNameTheFileAndTheKey) {
  struct Case {
    std::string yaml, key;
  };
  const std::vector<Case> cases = {
      {"aircraft:\n  - {id: 1}\n  - {id: 1}\n", "aircraft[1].id"},
      {"emitters:\n  - {id: 1, wifi_mac: nope}\n", "emitters[0].wifi_mac"},
      {"aircraft:\n  - {autopilot: spi}\n", "aircraft[0].autopilot"},
      {"aircraft:\n  - {id: 40, autopilot: can}\n", "aircraft[0].id"},
      {"link: {model: erfc, centre_m: 400}\n", "link.centre_m"},
      {"noise: {sigma_db: -1}\n", "noise.sigma_db"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    try {
      const Config cfg = Config::FromString(c.yaml, "bad.yaml");
      Scenario::FromConfig(cfg);
      cfg.Finish();
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.key), std::string::npos) << e.what();
    }
  }
}

TEST(ScenarioFormat, EveryShippedScenarioLoads) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(MESHSENSE_SOURCE_DIR) +
                                                               "/deploy/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(Scenario::Load(entry.path().string()));
    ++n;
  }
  EXPECT_GE(n, 1);
}

}  // namespace
}  // namespace meshsense::sim
