#include "common/estimation/bearings.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/estimation/random.h"
#include "common/models/bearing.h"

namespace meshsense::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Bearings, WrappedInnovationAcrossPlusMinusPi) {
  // Target due "south" (-x) of the sensor: the bearing is near +-pi. A measurement of -pi + 0.01
  // and a prediction of pi - 0.01 differ by 0.02 rad, not by 2 pi - 0.02.
  for (int kind = 0; kind < 2; ++kind) {
    BearingsEkf ekf;
    BearingsUkf ukf;
    BearingEstimator& f = kind == 0 ? static_cast<BearingEstimator&>(ekf) : ukf;
    ASSERT_EQ(f.Reset(Vec4(-1000, 10, 0, 0), Vec4(100, 100, 1, 1).asDiagonal()), Status::kOk);
    ASSERT_EQ(f.Update(-kPi + 0.01, Eigen::Vector2d::Zero()), Status::kOk) << f.name();
    EXPECT_LT(std::abs(f.mean()[1] - 10), 25) << f.name();
    EXPECT_LT(std::abs(f.mean()[0] + 1000), 5) << f.name();
  }
}

TEST(Bearings, TracksAConstantVelocityTarget) {
  Rng rng(11);
  BearingsEkf ekf;
  BearingsUkf ukf;
  Vec4 truth(500, 300, 3, -2);
  const Vec4 x0(450, 350, 0, 0);
  const Mat4 p0 = Vec4(1e4, 1e4, 25, 25).asDiagonal();
  ASSERT_EQ(ekf.Reset(x0, p0), Status::kOk);
  ASSERT_EQ(ukf.Reset(x0, p0), Status::kOk);
  for (int k = 0; k < 300; ++k) {
    truth = models::CvTransition(1.0) * truth;
    // The sensor orbits the target at 300 m, so the geometry keeps changing (observability).
    const double a = 0.05 * k;
    const Eigen::Vector2d s = truth.head<2>() + 300.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
    const double z = models::BearingPredict(truth, s) + models::kBearingSigmaRad * rng.Normal();
    for (BearingEstimator* f :
         {static_cast<BearingEstimator*>(&ekf), static_cast<BearingEstimator*>(&ukf)}) {
      ASSERT_EQ(f->Predict(1.0), Status::kOk);
      ASSERT_EQ(f->Update(z, s), Status::kOk);
    }
  }
  EXPECT_LT((ekf.mean() - truth).head<2>().norm(), 60);
  EXPECT_LT((ukf.mean() - truth).head<2>().norm(), 60);
}

TEST(Bearings, RejectsBadInput) {
  BearingsUkf f;
  EXPECT_EQ(f.Update(0.1, Eigen::Vector2d::Zero()), Status::kNotInitialized);
  ASSERT_EQ(f.Reset(Vec4(10, 10, 0, 0), Mat4::Identity()), Status::kOk);
  const Vec4 x = f.mean();
  EXPECT_EQ(f.Update(std::numeric_limits<double>::quiet_NaN(), Eigen::Vector2d::Zero()),
            Status::kInvalidInput);
  EXPECT_EQ(f.Update(0.1, Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0)),
            Status::kInvalidInput);
  EXPECT_EQ(f.Predict(-1), Status::kInvalidInput);
  EXPECT_EQ(f.mean(), x);
}

}  // namespace
}  // namespace meshsense::estimation
