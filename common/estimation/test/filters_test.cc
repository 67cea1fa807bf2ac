// Sequential RSSI filters: exact linear cases, hard covariances, rejected inputs.
#include <cmath>
#include <limits>
#include <memory>

#include <gtest/gtest.h>

#include "common/estimation/ekf.h"
#include "common/estimation/pf.h"
#include "common/estimation/ukf.h"
#include "common/estimation/unscented.h"

namespace meshsense::estimation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Unscented, LinearMeasurementEqualsKalmanByHand) {
  // x = [1, 2], P = diag(4, 9), z = x0 + x1 + v, R = 1, z = 5:
  // S = 4 + 9 + 1 = 14, K = [4, 9] / 14, innovation 2,
  // x+ = [1 + 8/14, 2 + 18/14], P+ = P - K S K^T = [[40, -36], [-36, 45]] / 14.
  for (const UkfParams& params :
       {UkfParams::Thesis(), UkfParams::Default(), UkfParams{0.5, 2, 0}}) {
    UnscentedWeights w;
    ASSERT_TRUE(UnscentedWeights::For(2, params, &w));
    Eigen::Vector2d x(1, 2);
    Eigen::Matrix2d p = Eigen::Vector2d(4, 9).asDiagonal();
    const auto h = [](const Eigen::Vector2d& v) { return v[0] + v[1]; };
    ASSERT_EQ(UnscentedUpdate<2>(w, h, 5.0, 1.0, false, &x, &p), Status::kOk);
    EXPECT_NEAR(x[0], 1 + 8.0 / 14, 1e-12);
    EXPECT_NEAR(x[1], 2 + 18.0 / 14, 1e-12);
    EXPECT_NEAR(p(0, 0), 40.0 / 14, 1e-12);
    EXPECT_NEAR(p(0, 1), -36.0 / 14, 1e-12);
    EXPECT_NEAR(p(1, 0), -36.0 / 14, 1e-12);
    EXPECT_NEAR(p(1, 1), 45.0 / 14, 1e-12);
  }
}

TEST(Unscented, ThesisPresetWeights) {
  UnscentedWeights w;
  ASSERT_TRUE(UnscentedWeights::For(4, UkfParams::Thesis(), &w));
  EXPECT_NEAR(w.gamma, std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(w.wm0, -1.0 / 3, 1e-15);
  EXPECT_NEAR(w.wc0, 5.0 / 3, 1e-15);
  EXPECT_NEAR(w.wi, 1.0 / 6, 1e-15);
  EXPECT_FALSE(UnscentedWeights::For(4, UkfParams{1, 2, -4}, &w));  // n + lambda = 0
}

// Sensor straight above the estimate at 100 m: r = 100, log10 r = 2, H = [0, 0, 1, -20], linear
// in (kappa, alpha). x = [0, 0, 10, 3] -> h = -50; P = diag(eps, eps, 1, 0.01), R = 1, z = -47:
// S = 1 + 400 * 0.01 + 1 = 6, K = [0, 0, 1/6, -1/30], x+ = [0, 0, 10.5, 2.9],
// P+ kk = 5/6, ka = 1/30, aa = 1/300.
void ExpectHandComputedRssiUpdate(RssiEstimator& f) {
  const double eps = 1e-10;
  ASSERT_EQ(f.Reset(Vec4(0, 0, 10, 3), Vec4(eps, eps, 1, 0.01).asDiagonal()), Status::kOk);
  ASSERT_EQ(f.Update(-47.0, Vec3(0, 0, 100), 1.0), Status::kOk) << f.name();
  const Vec4 x = f.mean();
  const Mat4 p = f.covariance();
  EXPECT_NEAR(x[0], 0, 1e-12) << f.name();
  EXPECT_NEAR(x[1], 0, 1e-12) << f.name();
  EXPECT_NEAR(x[2], 10.5, 1e-12) << f.name();
  EXPECT_NEAR(x[3], 2.9, 1e-12) << f.name();
  EXPECT_NEAR(p(2, 2), 5.0 / 6, 1e-12) << f.name();
  EXPECT_NEAR(p(2, 3), 1.0 / 30, 1e-12) << f.name();
  EXPECT_NEAR(p(3, 2), 1.0 / 30, 1e-12) << f.name();
  EXPECT_NEAR(p(3, 3), 1.0 / 300, 1e-12) << f.name();
  EXPECT_NEAR(p(0, 0), eps, 1e-12) << f.name();
}

TEST(RssiFilters, EkfAndUkfEqualHandComputedKalmanUpdate) {
  RssiEkf ekf;
  RssiUkf ukf_default;
  RssiUkf ukf_thesis(RssiTuning::Thesis(), UkfParams::Thesis());
  ExpectHandComputedRssiUpdate(ekf);
  ExpectHandComputedRssiUpdate(ukf_default);
  ExpectHandComputedRssiUpdate(ukf_thesis);
}

TEST(RssiFilters, PredictAddsScaledProcessNoise) {
  RssiUkf f;
  const Mat4 p0 = RssiTuning::Thesis().p0;
  ASSERT_EQ(f.Reset(Vec4(1, 2, 11.5, 3.5), p0), Status::kOk);
  ASSERT_EQ(f.Predict(0.4), Status::kOk);  // two steps of 0.2 s
  EXPECT_NEAR(f.covariance()(0, 0), 2e4 + 2e-2, 1e-9);
  EXPECT_NEAR(f.covariance()(3, 3), 2e-4 + 1e-8, 1e-15);
}

std::unique_ptr<RssiEstimator> Make(int kind) {
  switch (kind) {
    case 0:
      return std::make_unique<RssiEkf>();
    case 1:
      return std::make_unique<RssiUkf>();
    case 2:
      return std::make_unique<RssiUkf>(RssiTuning::Thesis(), UkfParams::Thesis());
    case 3:
      return std::make_unique<RssiUkf2>();
    default: {
      PfOptions o;
      o.particles = 500;
      return std::make_unique<RssiParticleFilter>(RssiTuning::Thesis(), o);
    }
  }
}

TEST(RssiFilters, IllConditionedCovarianceDoesNotBreakTheUpdate) {
  // Condition numbers of 1e24 (Stone Soup's hard case) and a nearly singular correlation.
  Mat4 huge = Vec4(1e12, 1e12, 1e-12, 1e-12).asDiagonal();
  Mat4 corr = RssiTuning::Thesis().p0;
  corr(0, 1) = corr(1, 0) = (1 - 1e-9) * 2e4;
  for (int kind = 0; kind < 4; ++kind) {
    for (const Mat4& p0 : {huge, corr}) {
      auto f = Make(kind);
      ASSERT_EQ(f->Reset(Vec4(300, -200, 11.5, 3.5), p0), Status::kOk);
      for (int i = 0; i < 20; ++i) {
        const Vec3 s(100.0 * std::cos(0.3 * i), 100.0 * std::sin(0.3 * i), 100);
        const Status st = f->Update(-70.0 + (i % 3), s);
        ASSERT_TRUE(st == Status::kOk || st == Status::kNumericalFailure) << f->name();
        ASSERT_EQ(f->Predict(0.2), Status::kOk) << f->name();
      }
      EXPECT_GE(f->updates(), 19) << f->name();
      EXPECT_TRUE(f->mean().allFinite()) << f->name();
      Mat4 p = f->covariance();
      if (kind == 3) p.bottomRightCorner<2, 2>() = Eigen::Matrix2d::Identity();
      EXPECT_TRUE(SymmetrizeAndCheck<4>(&p)) << f->name();
    }
  }
}

TEST(RssiFilters, RejectsBadInputAndKeepsState) {
  for (int kind = 0; kind < 5; ++kind) {
    auto f = Make(kind);
    EXPECT_EQ(f->Update(-60, Vec3(0, 0, 100)), Status::kNotInitialized) << f->name();
    EXPECT_EQ(f->Predict(0.2), Status::kNotInitialized);
    Mat4 bad = RssiTuning::Thesis().p0;
    bad(0, 0) = -1;
    EXPECT_EQ(f->Reset(Vec4(0, 0, 11.5, 3.5), bad), Status::kInvalidInput);
    EXPECT_EQ(f->Reset(Vec4(kNaN, 0, 11.5, 3.5), RssiTuning::Thesis().p0), Status::kInvalidInput);
    ASSERT_EQ(f->Reset(Vec4(10, 20, 11.5, 3.5), RssiTuning::Thesis().p0), Status::kOk);
    const Vec4 x = f->mean();
    const Mat4 p = f->covariance();
    EXPECT_EQ(f->Update(kNaN, Vec3(0, 0, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(kInf, Vec3(0, 0, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(-60, Vec3(kNaN, 0, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(-60, Vec3(0, -kInf, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(-500, Vec3(0, 0, 100)), Status::kInvalidInput);  // out of range
    EXPECT_EQ(f->Update(1e3, Vec3(0, 0, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(-60, Vec3(1e9, 0, 100)), Status::kInvalidInput);
    EXPECT_EQ(f->Update(-60, Vec3(0, 0, 100), kNaN), Status::kInvalidInput);
    EXPECT_EQ(f->Predict(-1), Status::kInvalidInput);
    EXPECT_EQ(f->Predict(kNaN), Status::kInvalidInput);
    EXPECT_EQ(f->Predict(kInf), Status::kInvalidInput);
    EXPECT_EQ(f->status(), Status::kInvalidInput);
    EXPECT_EQ(f->rejected(), 15);
    EXPECT_EQ(f->mean(), x) << f->name();
    EXPECT_EQ(f->covariance(), p) << f->name();
    EXPECT_EQ(f->Update(-60, Vec3(0, 0, 100)), Status::kOk);
    EXPECT_EQ(f->status(), Status::kOk);
  }
}

TEST(RssiFilters, FailedUkfUpdateLeavesStateUnchanged) {
  // Weights with a negative covariance centre weight and a huge prior: if an update cannot keep
  // P positive definite it must say so and change nothing.
  RssiUkf f(RssiTuning::Thesis(), UkfParams{1.0, -3.0, -1.0});
  ASSERT_EQ(f.Reset(Vec4(0, 0, 11.5, 3.5), Vec4(1e6, 1e6, 1e2, 1.0).asDiagonal()), Status::kOk);
  int failures = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec4 x = f.mean();
    const Mat4 p = f.covariance();
    const Vec3 s(150.0 * std::cos(0.1 * i), 150.0 * std::sin(0.1 * i), 100);
    const Status st = f.Update(-40.0 - (i % 7) * 5.0, s, 0.01);
    if (st != Status::kOk) {
      ASSERT_EQ(st, Status::kNumericalFailure);
      EXPECT_EQ(f.mean(), x);
      EXPECT_EQ(f.covariance(), p);
      ++failures;
    }
    Mat4 pc = f.covariance();
    ASSERT_TRUE(SymmetrizeAndCheck<4>(&pc));
  }
  RecordProperty("failures", failures);
}

}  // namespace
}  // namespace meshsense::estimation
