// Gaussian-sum UKF: initialisation over the listening disc, convergence, pruning and merging,
// transactional failure, and the seeded ANEES test of the default filter.
#include "common/estimation/gaussian_sum.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/estimation/consistency.h"
#include "common/estimation/random.h"
#include "common/estimation/simulate.h"
#include "common/estimation/ukf.h"
#include "common/lab/filter_experiment.h"

namespace meshsense::estimation {
namespace {

const Eigen::Vector2d kRadio(models::kKappaTruth, models::kAlphaTruth);
const Eigen::Matrix2d kRadioCov = RssiTuning::Thesis().p0.bottomRightCorner<2, 2>();

TEST(GaussianSumUkf, InitializeDiscMatchesTheUniformDisc) {
  RssiGaussianSumUkf f(RssiTuning::Default());
  ASSERT_EQ(f.InitializeDisc(Vec3(100, -50, 100), kRadio, kRadioCov), Status::kOk);
  EXPECT_TRUE(f.initialized());
  EXPECT_GT(f.components(), 150);
  EXPECT_LE(f.components(), f.options().max_components);
  // Uniform disc of radius R: variance R^2 / 4 per axis, plus the components' own variance.
  const double r = f.options().listen_radius_m;
  const double sd = f.options().sigma_fraction * f.options().spacing_m;
  EXPECT_NEAR(f.mean()[0], 100, 1.0);
  EXPECT_NEAR(f.mean()[1], -50, 1.0);
  EXPECT_NEAR(f.covariance()(0, 0), r * r / 4 + sd * sd, 0.05 * r * r / 4);
  EXPECT_NEAR(f.covariance()(2, 2), kRadioCov(0, 0), 1e-15);
  double wsum = 0;
  for (int i = 0; i < f.components(); ++i) wsum += f.component_weight(i);
  EXPECT_NEAR(wsum, 1.0, 1e-12);
}

TEST(GaussianSumUkf, InitializeGaussianSplitsAWidePrior) {
  RssiGaussianSumUkf f(RssiTuning::Default());
  Mat4 p0 = RssiTuning::Thesis().p0;
  p0(0, 0) = 4e4;
  p0(0, 1) = p0(1, 0) = 5e3;
  const Vec4 x0(300, -200, 11.5, 3.5);
  ASSERT_EQ(f.InitializeGaussian(x0, p0), Status::kOk);
  EXPECT_GT(f.components(), 20);
  EXPECT_NEAR((f.mean() - x0).head<2>().norm(), 0, 1e-6);
  // The mixture keeps the prior's position covariance (within the grid's discretisation).
  EXPECT_NEAR(f.covariance()(0, 0), p0(0, 0), 0.03 * p0(0, 0));
  EXPECT_NEAR(f.covariance()(1, 1), p0(1, 1), 0.03 * p0(1, 1));
  EXPECT_NEAR(f.covariance()(0, 1), p0(0, 1), 0.03 * p0(0, 0));
  // A prior narrower than one component is a single UKF.
  ASSERT_EQ(f.InitializeGaussian(x0, Vec4(100, 100, 1e-7, 2e-4).asDiagonal()), Status::kOk);
  EXPECT_EQ(f.components(), 1);
}

TEST(GaussianSumUkf, SingleComponentIsTheUkf) {
  // After Reset the mixture is one component and every update is the UKF's.
  RssiGaussianSumUkf gs(RssiTuning::Default());
  RssiUkf ukf(RssiTuning::Default());
  const Vec4 x0(150, 80, 11.4, 3.49);
  ASSERT_EQ(gs.Reset(x0, RssiTuning::Default().p0), Status::kOk);
  ASSERT_EQ(ukf.Reset(x0, RssiTuning::Default().p0), Status::kOk);
  Rng rng(2);
  const Vec4 truth(0, 0, 11.5, 3.5);
  for (int i = 0; i < 300; ++i) {
    const Vec3 s(250 * std::cos(0.02 * i), 250 * std::sin(0.02 * i), 100);
    const double z = SimulateRssi(truth, s, 2.9, false, rng);
    ASSERT_EQ(gs.Predict(0.2), Status::kOk);
    ASSERT_EQ(ukf.Predict(0.2), Status::kOk);
    ASSERT_EQ(gs.Update(z, s), Status::kOk);
    ASSERT_EQ(ukf.Update(z, s), Status::kOk);
  }
  EXPECT_EQ(gs.components(), 1);
  EXPECT_NEAR((gs.mean() - ukf.mean()).norm(), 0, 1e-9);
  EXPECT_NEAR((gs.covariance() - ukf.covariance()).norm(), 0, 1e-9);
}

TEST(GaussianSumUkf, ResolvesTheRangeAmbiguityOnAFlight) {
  for (uint64_t seed : {3u, 4u, 5u}) {
    Rng rng(seed);
    const Vec4 truth(0, 0, 11.5, 3.5);
    WaypointOptions wo;
    const Trajectory tr = WaypointPattern(wo, models::Pose2{400, -300, 2.0}, 300, 0.2, rng);
    const auto ms = SimulateBeacons(tr, truth, BeaconOptions{}, rng);
    for (bool fix : {false, true}) {
      GaussianSumOptions go;
      go.fix_radio = fix;
      RssiGaussianSumUkf f(RssiTuning::Default(), UkfParams::Default(), go);
      ASSERT_EQ(f.InitializeDisc(ms.front().sensor, kRadio, kRadioCov), Status::kOk);
      const int start = f.components();
      for (size_t k = 0; k < ms.size(); ++k) {
        if (k > 0) {
          ASSERT_EQ(f.Predict(0.2), Status::kOk);
        }
        ASSERT_EQ(f.Update(ms[k]), Status::kOk);
      }
      EXPECT_LT(f.components(), start / 20) << seed;
      const double err = (f.mean() - truth).head<2>().norm();
      EXPECT_LT(err, 15.0) << seed << " " << f.name();
      EXPECT_LT(PositionNees(f.mean(), f.covariance(), truth), 20.0) << seed << " " << f.name();
      if (fix) {
        EXPECT_NEAR(f.mean()[2], kRadio[0], 1e-12);  // held fixed
        EXPECT_EQ(f.covariance()(3, 3), 0.0);
      }
    }
  }
}

TEST(GaussianSumUkf, RejectsBadInputAndKeepsTheMixture) {
  RssiGaussianSumUkf f;
  EXPECT_EQ(f.Update(-60, Vec3(0, 0, 100)), Status::kNotInitialized);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.InitializeDisc(Vec3(nan, 0, 100), kRadio, kRadioCov), Status::kInvalidInput);
  EXPECT_EQ(f.InitializeDisc(Vec3(0, 0, 100), kRadio, -kRadioCov), Status::kInvalidInput);
  ASSERT_EQ(f.InitializeDisc(Vec3(0, 0, 100), kRadio, kRadioCov), Status::kOk);
  const int k = f.components();
  const Vec4 m = f.mean();
  EXPECT_EQ(f.Update(nan, Vec3(0, 0, 100)), Status::kInvalidInput);
  EXPECT_EQ(f.Update(-60, Vec3(0, nan, 100)), Status::kInvalidInput);
  EXPECT_EQ(f.Predict(-0.2), Status::kInvalidInput);
  EXPECT_EQ(f.components(), k);
  EXPECT_EQ(f.mean(), m);
}

TEST(GaussianSumUkf, FailedUpdateLeavesTheMixtureUnchanged) {
  // Weights for which every component's update breaks P (negative centre covariance weight and an
  // almost noiseless measurement far from the prediction): the whole update must fail cleanly.
  RssiGaussianSumUkf f(RssiTuning::Default(), UkfParams{1.0, -30.0, -1.0});
  ASSERT_EQ(f.Reset(Vec4(0, 0, 11.5, 3.5), Vec4(1e6, 1e6, 1e2, 1.0).asDiagonal()), Status::kOk);
  int failures = 0;
  for (int i = 0; i < 100; ++i) {
    const Vec4 m = f.mean();
    const Mat4 p = f.covariance();
    const Status st = f.Update(-40.0 - (i % 7) * 5.0, Vec3(150.0 * i, 0, 100), 1e-6);
    if (st != Status::kOk) {
      ASSERT_EQ(st, Status::kNumericalFailure);
      EXPECT_EQ(f.mean(), m);
      EXPECT_EQ(f.covariance(), p);
      ++failures;
    }
  }
  EXPECT_GT(failures, 0);
}

// The statistical test of the issue. A consistent filter's ANEES over 50 runs (position NEES,
// 2 dof, at the end of the flight) lies in [1.48, 2.59] with 95% probability; the seed is fixed
// (and differs from the one `meshsense-lab filters` reports), so the test is deterministic.
TEST(GaussianSumUkf, DefaultUkfAneesInThe95PercentIntervalOver50Runs) {
  FilterExperimentConfig c;
  c.run_pf = false;
  c.run_batch = false;
  const int runs = 50;
  double nees = 0, se = 0, crlb2 = 0;
  for (int r = 0; r < runs; ++r) {
    const FilterRunResult res = RunFilterExperiment(c, DeriveSeed(7, r));
    for (const auto& m : res.filters) {
      if (m.name != "ukf") continue;
      nees += m.final_nees;
      se += m.final_m * m.final_m;
    }
    crlb2 += res.crlb_final_m * res.crlb_final_m;
  }
  const Interval iv = AneesInterval(runs);
  EXPECT_NEAR(iv.lo, 1.48, 0.005);
  EXPECT_NEAR(iv.hi, 2.59, 0.005);
  EXPECT_TRUE(iv.Contains(nees / runs)) << "ANEES " << nees / runs;
  EXPECT_LE(std::sqrt(se / crlb2), 1.5) << "final RMS / CRLB";
}

TEST(Experiment, SameSeedSameNumbers) {
  FilterExperimentConfig c;
  c.duration_s = 60;
  c.pf.particles = 300;
  const FilterRunResult a = RunFilterExperiment(c, 11), b = RunFilterExperiment(c, 11);
  ASSERT_EQ(a.filters.size(), b.filters.size());
  for (size_t i = 0; i < a.filters.size(); ++i) {
    EXPECT_EQ(a.filters[i].name, b.filters[i].name);
    EXPECT_EQ(a.filters[i].rms_m, b.filters[i].rms_m);
    EXPECT_EQ(a.filters[i].final_m, b.filters[i].final_m);
    EXPECT_EQ(a.filters[i].final_nees, b.filters[i].final_nees);
  }
  EXPECT_EQ(a.crlb_final_m, b.crlb_final_m);
}

}  // namespace
}  // namespace meshsense::estimation
