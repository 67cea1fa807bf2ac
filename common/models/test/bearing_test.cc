#include "common/models/bearing.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::models {
namespace {

TEST(Bearing, WrapIsHalfOpen) {
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, 1e-15);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * M_PI + 0.1), -M_PI + 0.1, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.2), -0.2, 1e-15);
}

TEST(Bearing, NorthIsZeroEastIsPlusHalfPi) {
  Eigen::Vector2d s(0, 0);
  EXPECT_NEAR(BearingPredict(Eigen::Vector4d(100, 0, 0, 0), s), 0, 1e-15);
  EXPECT_NEAR(BearingPredict(Eigen::Vector4d(0, 100, 0, 0), s), M_PI / 2, 1e-15);
}

TEST(Bearing, JacobianMatchesCentralDifferences) {
  const Eigen::Vector4d x(120, -40, 3, 1);
  const Eigen::Vector2d s(-30, 55);
  const auto j = BearingJacobian(x, s);
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector4d d = Eigen::Vector4d::Zero();
    d[i] = 1e-5;
    EXPECT_NEAR(j[i], (BearingPredict(x + d, s) - BearingPredict(x - d, s)) / 2e-5, 1e-8);
  }
  EXPECT_EQ(j[2], 0);
  EXPECT_EQ(j[3], 0);
}

TEST(Bearing, ConstantVelocity) {
  Eigen::Vector4d x(0, 0, 2, -1);
  Eigen::Vector4d n = CvTransition(3) * x;
  EXPECT_EQ(n, Eigen::Vector4d(6, -3, 2, -1));
  EXPECT_EQ(CvProcessNoise()(0, 0), 1.0);
  EXPECT_NEAR(CvProcessNoise()(3, 3), 0.01, 1e-15);
}

}  // namespace
}  // namespace meshsense::models
