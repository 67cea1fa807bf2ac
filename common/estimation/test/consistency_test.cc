#include "common/estimation/consistency.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::estimation {
namespace {

TEST(Consistency, AneesIntervalsOfTheThesis) {
  const Interval i50 = AneesInterval(50);
  EXPECT_NEAR(i50.lo, 1.48, 0.005);
  EXPECT_NEAR(i50.hi, 2.59, 0.005);
  const Interval i100 = AneesInterval(100);
  EXPECT_NEAR(i100.lo, 1.63, 0.005);
  EXPECT_NEAR(i100.hi, 2.41, 0.005);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963985, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.5, 100), 99.334, 0.01);
}

TEST(Consistency, PositionNees) {
  Mat4 p = Vec4(4, 9, 1, 1).asDiagonal();
  EXPECT_NEAR(PositionNees(Vec4(2, 3, 0, 0), p, Vec4::Zero()), 1 + 1, 1e-12);
  p(0, 0) = -1;
  EXPECT_TRUE(std::isnan(PositionNees(Vec4(2, 3, 0, 0), p, Vec4::Zero())));
}

TEST(Consistency, CrlbShrinksWithMoreMeasurementsAndHonoursThePrior) {
  const Vec4 truth(0, 0, 11.5, 3.5);
  std::vector<Vec3> s;
  for (int i = 0; i < 100; ++i) {
    const double a = 0.0628 * i;
    s.push_back(Vec3(200 * std::cos(a), 200 * std::sin(a), 100));
  }
  const Mat4 p0 = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  const double c100 = CrlbPositionRmse(RssiInformation(s, truth, 2.9, &p0));
  s.insert(s.end(), s.begin(), s.end());
  const double c200 = CrlbPositionRmse(RssiInformation(s, truth, 2.9, &p0));
  EXPECT_NEAR(c200, c100 / std::sqrt(2.0), 0.01 * c100);
  // Only the prior: sqrt(2e4 + 2e4).
  EXPECT_NEAR(CrlbPositionRmse(RssiInformation({}, truth, 2.9, &p0)), 200.0, 1e-9);
  // Without a prior, one orbit cannot separate range from kappa and alpha well.
  EXPECT_GT(CrlbPositionRmse(RssiInformation(s, truth, 2.9)), c200);
}

}  // namespace
}  // namespace meshsense::estimation
