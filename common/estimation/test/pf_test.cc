// Particle filter: disc initialisation, convergence with resampling and roughening, bounds.
#include "common/estimation/pf.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/estimation/consistency.h"
#include "common/estimation/random.h"
#include "common/estimation/simulate.h"

namespace meshsense::estimation {
namespace {

TEST(ParticleFilter, DiscInitialisationMoments) {
  PfOptions o;
  o.particles = 20000;
  RssiParticleFilter f(RssiTuning::Thesis(), o);
  ASSERT_EQ(f.InitializeDisc(Vec3(10, 20, 100), Eigen::Vector2d(11.5, 3.5),
                             Eigen::Vector2d(1e-7, 2e-4).asDiagonal()),
            Status::kOk);
  // Uniform disc of radius 800: mean at the centre, variance 800^2 / 4 per axis.
  EXPECT_NEAR(f.mean()[0], 10, 10);
  EXPECT_NEAR(f.mean()[1], 20, 10);
  EXPECT_NEAR(f.covariance()(0, 0), 160000, 6000);
  EXPECT_NEAR(f.covariance()(3, 3), 2e-4, 1e-5);
}

TEST(ParticleFilter, ConvergesWithResamplingAndStaysInBounds) {
  Rng rng(21);
  const Vec4 truth(50, -40, 11.5, 3.5);
  WaypointOptions wo;
  wo.center = truth.head<2>();
  const Trajectory tr = WaypointPattern(wo, models::Pose2{-300, 300, 0.0}, 300, 0.2, rng);
  const auto ms = SimulateBeacons(tr, truth, BeaconOptions{}, rng);
  PfOptions o;
  o.particles = 2000;
  o.alpha_min = 2.0;
  o.alpha_max = 6.0;
  RssiParticleFilter f(RssiTuning::Thesis(), o);
  ASSERT_EQ(f.InitializeDisc(ms.front().sensor, Eigen::Vector2d(11.5, 3.5),
                             Eigen::Vector2d(1e-7, 2e-4).asDiagonal()),
            Status::kOk);
  for (size_t k = 0; k < ms.size(); ++k) {
    if (k > 0) {
      ASSERT_EQ(f.Predict(0.2), Status::kOk);
    }
    ASSERT_EQ(f.Update(ms[k]), Status::kOk);
    ASSERT_GE(f.ess(), 1.0 - 1e-9);
    ASSERT_LE(f.ess(), f.particles() + 1e-9);
  }
  EXPECT_GT(f.resamples(), 10);
  EXPECT_LT((f.mean() - truth).head<2>().norm(), 15.0);
  EXPECT_GE(f.mean()[3], 2.0);
  EXPECT_LE(f.mean()[3], 6.0);
  EXPECT_TRUE(std::isfinite(PositionNees(f.mean(), f.covariance(), truth)));
}

}  // namespace
}  // namespace meshsense::estimation
