// The shared small rules (units.h): angle wrapping, seconds to nanoseconds, percentiles.
#include "common/util/units.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense {
namespace {

TEST(Units, WrapAngleIsInMinusPiToPi) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapAngle(M_PI), M_PI);   // pi stays pi
  EXPECT_DOUBLE_EQ(WrapAngle(-M_PI), M_PI);  // -pi is pi
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * M_PI, 1e-15);
  EXPECT_NEAR(WrapAngle(100.0), std::remainder(100.0, 2 * M_PI), 1e-12);
  for (double a = -20; a <= 20; a += 0.37) {
    const double w = WrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(w - a, 2 * M_PI), 0.0, 1e-12);
  }
}

TEST(Units, SecondsToNsRoundsToNearest) {
  EXPECT_EQ(SecondsToNs(1.0), 1'000'000'000);
  EXPECT_EQ(SecondsToNs(0.1), 100'000'000);  // not 99'999'999
  EXPECT_EQ(SecondsToNs(-0.5e-9), -1);       // half away from zero
  EXPECT_EQ(SecondsToNs(2.4e-9), 2);
}

TEST(Units, PercentileByNearestRank) {
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  EXPECT_EQ(Percentile({3, 1, 2}, 0.5), 2.0);
  EXPECT_EQ(Percentile({1, 2, 3, 4}, 0.0), 1.0);
  EXPECT_EQ(Percentile({1, 2, 3, 4}, 1.0), 4.0);
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.99), 99.0);
}

}  // namespace
}  // namespace meshsense
