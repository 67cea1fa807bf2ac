#include "common/models/unicycle.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::models {
namespace {

TEST(Unicycle, StraightFlight) {
  Pose2 s{10, 20, 0.5};
  Pose2 n = UnicycleStep(s, 0.0, 18.0, 2.0);
  EXPECT_NEAR(n.x_m, 10 + 36 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(n.y_m, 20 + 36 * std::sin(0.5), 1e-12);
  EXPECT_NEAR(n.psi_rad, 0.5, 0);
}

TEST(Unicycle, ClosesACircleAfterTwoPiOverOmega) {
  const Airframe a = Airframe::Tempest();
  const double omega = a.omega_max_rps;
  const double period = 2 * M_PI / omega;
  const int steps = 96;  // even: the point opposite the start is sampled
  Pose2 s{5, -7, 1.0};
  double max_dist = 0;
  for (int i = 0; i < steps; ++i) {
    s = UnicycleStep(s, omega, a.v0_mps, period / steps);
    max_dist = std::max(max_dist, std::hypot(s.x_m - 5, s.y_m + 7));
  }
  EXPECT_NEAR(s.x_m, 5, 1e-9);
  EXPECT_NEAR(s.y_m, -7, 1e-9);
  EXPECT_NEAR(std::remainder(s.psi_rad - 1.0, 2 * M_PI), 0, 1e-12);
  EXPECT_NEAR(max_dist, 2 * a.v0_mps / omega, 1e-6);  // diameter 2 v / omega
}

TEST(Unicycle, OneBigStepEqualsManySmallOnes) {
  Pose2 a{0, 0, 0}, b{0, 0, 0};
  a = UnicycleStep(a, -0.3, 14, 1.0);
  for (int i = 0; i < 1000; ++i) b = UnicycleStep(b, -0.3, 14, 1e-3);
  EXPECT_NEAR(a.x_m, b.x_m, 1e-9);
  EXPECT_NEAR(a.y_m, b.y_m, 1e-9);
}

TEST(Airframe, BankAndTurnRate) {
  const Airframe t = Airframe::Tempest(), x = Airframe::SkywalkerX8();
  EXPECT_NEAR(BankForTurnRate(t.v0_mps, t.omega_max_rps), 30 * kDegToRad, 0.5 * kDegToRad);
  EXPECT_NEAR(BankForTurnRate(x.v0_mps, x.omega_max_rps), 30 * kDegToRad, 0.5 * kDegToRad);
  EXPECT_NEAR(TurnRateForBank(14, BankForTurnRate(14, 0.2)), 0.2, 1e-12);
  EXPECT_THROW(Airframe::ByName("cessna"), std::invalid_argument);
  EXPECT_EQ(Airframe::ByName("skywalker-x8").v0_mps, 14);
}

}  // namespace
}  // namespace meshsense::models
