#include "common/mesh/link_fit.h"

#include <random>

#include <gtest/gtest.h>

namespace meshsense::mesh {
namespace {

LinkObservations Simulate(const models::LinkModel& truth, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(0, 900);
  std::uniform_real_distribution<double> u(0, 1);
  LinkObservations obs;
  for (int i = 0; i < n; ++i) {
    const double d = dist(rng);
    obs.Add(d, u(rng) < truth.Beta(d));
  }
  return obs;
}

TEST(LinkFit, RecoversATruthThatDiffersFromThePrior) {
  // Truth center 400 m (prior 461 m): 3000 heartbeats, about 50 minutes of one 1 Hz link.
  const auto truth = models::LinkModel::Erfc(400, 160, 0.06);
  const LinkFit fit = FitLinkModel(Simulate(truth, 3000, 7));
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.model.center_m, 400, 40) << "within 10%";
  EXPECT_NEAR(fit.model.width_m, 160, 0.25 * 160);
  EXPECT_NEAR(fit.model.offset, 0.06, 0.04);
  EXPECT_LT(fit.rmse, 0.2);
  EXPECT_LT(fit.log_likelihood, 0);
  EXPECT_EQ(fit.observations, 3000u);
}

TEST(LinkFit, FewObservationsStayAtThePrior) {
  const LinkFit none = FitLinkModel(LinkObservations{});
  EXPECT_FALSE(none.ok);
  EXPECT_EQ(none.model.center_m, 461);
  // 60 observations from a very different link move the fit only part of the way.
  const LinkFit few =
      FitLinkModel(Simulate(models::LinkModel::Erfc(250, 100, 0.05), 60, 3), {}, 50);
  ASSERT_TRUE(few.ok);
  EXPECT_GT(few.model.center_m, 250);
}

TEST(LinkFit, ThesisTruthStaysThesis) {
  const LinkFit fit = FitLinkModel(Simulate(models::LinkModel::Thesis(), 5000, 11));
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.model.center_m, 461, 0.1 * 461);
}

}  // namespace
}  // namespace meshsense::mesh
