#include "common/estimation/simulate.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/models/bearing.h"
#include "common/models/rssi.h"

namespace meshsense::estimation {
namespace {

TEST(Random, DeterministicAndRoughlyNormal) {
  Rng a(42), b(42);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.Normal();
    ASSERT_EQ(x, b.Normal());
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0, 0.01);    // 4.5 sigma
  EXPECT_NEAR(s2 / n, 1, 0.015);  // 4.7 sigma
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(1, 1));
}

TEST(Simulate, OrbitKeepsRadiusAndSpeed) {
  OrbitOptions o;
  o.center = Eigen::Vector2d(100, -50);
  o.radius_m = 250;
  const Trajectory t = Orbit(o, 60, 0.2);
  ASSERT_EQ(t.size(), 301u);
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    EXPECT_NEAR((t[k].position.head<2>() - o.center).norm(), 250, 1e-9);
    EXPECT_NEAR(t[k].position[2], 100, 0);
    const double chord = (t[k + 1].position - t[k].position).norm();
    EXPECT_NEAR(chord, 18 * 0.2, 1e-3);
    // Heading points along the motion.
    const Vec3 d = t[k + 1].position - t[k].position;
    EXPECT_NEAR(std::cos(t[k].psi_rad) * d[0] + std::sin(t[k].psi_rad) * d[1], chord, 1e-2);
  }
}

TEST(Simulate, WaypointPatternStaysNearAndRespectsTurnRate) {
  Rng rng(5);
  WaypointOptions o;
  const Trajectory t = WaypointPattern(o, models::Pose2{-300, 100, 1.0}, 300, 0.2, rng);
  ASSERT_EQ(t.size(), 1501u);
  double max_r = 0;
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    max_r = std::max(max_r, t[k].position.head<2>().norm());
    const double dpsi = std::abs(models::WrapAngle(t[k + 1].psi_rad - t[k].psi_rad));
    EXPECT_LE(dpsi, o.airframe.omega_max_rps * 0.2 + 1e-12);
    EXPECT_NEAR((t[k + 1].position - t[k].position).norm(), 18 * 0.2, 1e-3);
  }
  EXPECT_LT(max_r, 700);
}

TEST(Simulate, BeaconsAtFiveHertzWithinTheListeningRadius) {
  OrbitOptions o;
  o.radius_m = 600;
  o.center = Eigen::Vector2d(500, 0);
  const Trajectory t = Orbit(o, 100, 0.5);
  Rng rng(1);
  BeaconOptions b;
  b.vehicle = 2;
  b.first_seq = 10;
  const Vec4 e(0, 0, 11.5, 3.5);
  const auto ms = SimulateBeacons(t, e, b, rng);
  ASSERT_FALSE(ms.empty());
  EXPECT_LT(ms.size(), 500u);  // part of the orbit is out of range
  EXPECT_EQ(ms.front().seq, 10u);
  for (size_t i = 0; i < ms.size(); ++i) {
    EXPECT_EQ(ms[i].vehicle, 2u);
    EXPECT_LE(models::Range(e, ms[i].sensor), 800.0);
    if (i > 0) {
      EXPECT_EQ(ms[i].seq, ms[i - 1].seq + 1);
      EXPECT_EQ((ms[i].stamp_ns - ms[i - 1].stamp_ns) % 200000000, 0);
    }
  }
  // Quantised: values on the receiver's byte grid.
  b.quantize = true;
  Rng rng2(1);
  for (const auto& m : SimulateBeacons(t, e, b, rng2)) {
    const double byte = (m.rssi_dbm + 123.1) / 0.51;
    EXPECT_NEAR(byte, std::round(byte), 1e-9);
  }
}

}  // namespace
}  // namespace meshsense::estimation
