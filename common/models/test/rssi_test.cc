#include "common/models/rssi.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::models {
namespace {

TEST(Rssi, PredictionAtKnownRanges) {
  const Vec4 x(0, 0, kKappaTruth, kAlphaTruth);
  // Directly overhead at 100 m: r = 100, h = 11.5 - 35 * 2 = -58.5 dBm.
  EXPECT_NEAR(RssiPredict(x, Vec3(0, 0, 100)), 11.5 - 70.0, 1e-12);
  // 3-D range: (300, 400, 0) -> 500 m... with altitude 0 for the check.
  EXPECT_NEAR(Range(x, Vec3(300, 400, 0)), 500.0, 1e-12);
  EXPECT_NEAR(Range(x, Vec3(0, 0, 0)), kMinRangeM, 0);
}

TEST(Rssi, JacobianMatchesCentralDifferences) {
  const Vec4 x(123.0, -45.0, 10.6, 3.48);
  const Vec3 s(-200.0, 310.0, 100.0);
  double h = 0;
  const Row4 j = RssiJacobian(x, s, &h);
  EXPECT_NEAR(h, RssiPredict(x, s), 1e-12);
  for (int i = 0; i < 4; ++i) {
    Vec4 d = Vec4::Zero();
    d[i] = 1e-6 * std::max(1.0, std::abs(x[i]));
    const double num = (RssiPredict(x + d, s) - RssiPredict(x - d, s)) / (2 * d[i]);
    EXPECT_NEAR(j[i], num, 1e-6 * std::max(1.0, std::abs(num))) << i;
  }
  // Signs: the sensor is at smaller x, so a larger emitter x means a longer range, lower power.
  EXPECT_LT(j[0], 0);
  EXPECT_EQ(j[2], 1.0);
}

TEST(Rssi, ReceiverByteConversion) {
  EXPECT_NEAR(ReceiverByteToDbm(0), -123.1, 1e-12);
  EXPECT_NEAR(ReceiverByteToDbm(100), -72.1, 1e-12);
  EXPECT_EQ(DbmToReceiverByte(-72.1), 100);
  EXPECT_EQ(DbmToReceiverByte(-500), 0);
  EXPECT_EQ(DbmToReceiverByte(50), 255);
  for (int b = 0; b <= 255; ++b) EXPECT_EQ(DbmToReceiverByte(ReceiverByteToDbm(b)), b);
}

}  // namespace
}  // namespace meshsense::models
