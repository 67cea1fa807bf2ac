#include "common/mesh/link_fit.h"

#include <cmath>
#include <random>
#include <vector>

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

// What a link monitor meets in a mission: heartbeats delivered far beyond the model's range (links
// made perfect at the end of an emulated mission), a curve that rises with distance, random
// delivery, each with up to a million heartbeats per bin. The fit must come back with a finite
// model every time. Before its parameters were held in range, a line-search step reached a NaN
// gradient and Ceres aborted the process in its Wolfe zoom (a CHECK, not an error return: the
// ground link monitor's crash of docs/operations.md "Link-model fit"); this test aborted then.
TEST(LinkFit, AdversarialObservationsGiveAFiniteModelAndNeverAbort) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> distance(0, 2600), u(0, 1);
  int fitted = 0;
  const int cases = 200;
  for (int k = 0; k < cases; ++k) {
    const int kind = k % 3;  // all delivered, a rising step, random
    const double step_m = distance(rng);
    const double scale = std::pow(10.0, 4 * u(rng));
    LinkObservations o;
    const int points = std::uniform_int_distribution<int>(1, 1000)(rng);
    for (int i = 0; i < points; ++i) {
      const double d = distance(rng);
      const auto sent = static_cast<uint64_t>((1 + 49 * u(rng)) * scale);
      const double p = kind == 0 ? 1.0 : kind == 1 ? (d > step_m ? 1.0 : 0.0) : u(rng);
      o.AddCounts(d, std::binomial_distribution<uint64_t>(sent, p)(rng), sent);
    }
    const LinkFit fit = FitLinkModel(o, {}, 10);
    ASSERT_TRUE(std::isfinite(fit.model.center_m) && std::isfinite(fit.model.width_m) &&
                std::isfinite(fit.model.offset))
        << "case " << k;
    EXPECT_GT(fit.model.width_m, 0.0) << "case " << k;
    for (double d : {0.0, 500.0, 2500.0}) {
      const double beta = fit.model.Beta(d);
      EXPECT_TRUE(beta >= 0.0 && beta <= 1.0) << "case " << k << " at " << d << " m: " << beta;
    }
    fitted += fit.ok;
  }
  EXPECT_GT(fitted, cases * 3 / 4) << "the solver gave up on most cases";
}

}  // namespace
}  // namespace meshsense::mesh
