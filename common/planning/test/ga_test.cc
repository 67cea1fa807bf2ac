#include "common/planning/ga.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/planning/test/test_scenarios.h"
#include "common/planning/utility.h"

namespace meshsense::planning {
namespace {

TEST(Ga, DeterministicForASeed) {
  Rng rng(3);
  Scenario s = test::RandomScenario(&rng, Comm::kMultihop, 2, 2, 10, false);
  UtilityEvaluator ev;
  ASSERT_EQ(ev.Init(s), "");
  const double bound = s.vehicles[1].omega_max_rps;
  auto f = [&](const double* u) { return ev.EvaluateCandidate(1, u); };
  GaOptions o;
  o.max_evaluations = 800;
  o.seed = 42;
  const auto seeds = ThesisSeeds(10, bound, nullptr, 0);
  GaResult a = MaximiseGa(f, 10, bound, seeds, o);
  GaResult b = MaximiseGa(f, 10, bound, seeds, o);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.evaluations, 800);
  o.seed = 43;
  GaResult c = MaximiseGa(f, 10, bound, seeds, o);
  EXPECT_NE(a.u, c.u);
}

TEST(Ga, NeverLeavesTheTurnRateBounds) {
  const double bound = 0.3;
  int outside = 0, calls = 0;
  // The unconstrained optimum lies far outside the bounds: the GA must push against them.
  auto f = [&](const double* u) {
    double v = 0;
    for (int t = 0; t < 12; ++t) {
      if (std::abs(u[t]) > bound) ++outside;
      v -= (u[t] - (t % 2 ? 5.0 : -5.0)) * (u[t] - (t % 2 ? 5.0 : -5.0));
    }
    ++calls;
    return v;
  };
  GaOptions o;
  o.max_evaluations = 3000;
  std::vector<std::vector<double>> seeds = {std::vector<double>(12, 9.0)};  // out of bounds
  GaResult r = MaximiseGa(f, 12, bound, seeds, o);
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(calls, 3000);
  for (int t = 0; t < 12; ++t) {
    EXPECT_LE(std::abs(r.u[t]), bound);
    EXPECT_NEAR(r.u[t], t % 2 ? bound : -bound, 1e-3);
  }
}

TEST(Ga, SeedsComeFirstInOrder) {
  const int steps = 10;
  const double bound = 0.4;
  std::vector<double> prev(steps);
  for (int t = 0; t < steps; ++t) prev[t] = 0.03 * t;
  const auto seeds = ThesisSeeds(steps, bound, &prev, 5);
  ASSERT_EQ(seeds.size(), 4u);
  EXPECT_DOUBLE_EQ(seeds[0][0], prev[5]);
  EXPECT_DOUBLE_EQ(seeds[0][4], prev[9]);
  EXPECT_EQ(seeds[0][5], 0.0);  // padded with straight flight
  EXPECT_EQ(seeds[1], std::vector<double>(steps, 0.0));
  EXPECT_EQ(seeds[2], std::vector<double>(steps, -bound));
  EXPECT_EQ(seeds[3], std::vector<double>(steps, bound));
  std::vector<std::vector<double>> seen;
  auto f = [&](const double* u) {
    seen.emplace_back(u, u + steps);
    return 0.0;
  };
  GaOptions o;
  o.max_evaluations = 50;
  MaximiseGa(f, steps, bound, seeds, o);
  ASSERT_GE(seen.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(seen[i], seeds[i]);
}

TEST(Ga, FindsTheOptimumOfASmoothProblem) {
  const double bound = 0.35;
  auto f = [&](const double* u) {
    double v = 0;
    for (int t = 0; t < 10; ++t) v -= (u[t] - 0.02 * t) * (u[t] - 0.02 * t);
    return v;
  };
  GaOptions o;
  o.max_evaluations = 5000;
  GaResult r = MaximiseGa(f, 10, bound, ThesisSeeds(10, bound, nullptr, 0), o);
  EXPECT_GT(r.value, -1e-4);
}

TEST(Ga, BlocksHoldTheTurnRate) {
  GaOptions o;
  o.block = 5;
  o.max_evaluations = 200;
  bool held = true;
  auto f = [&](const double* u) {
    for (int t = 0; t < 12; ++t)
      if (u[t] != u[(t / 5) * 5]) held = false;
    return u[0] + u[11];
  };
  GaResult r = MaximiseGa(f, 12, 0.3, {}, o);
  EXPECT_TRUE(held);
  EXPECT_EQ(r.u.size(), 12u);
}

TEST(Ga, StopsOnTheTimeBudget) {
  GaOptions o;
  o.max_evaluations = 0;
  o.max_seconds = 0.05;
  auto f = [](const double* u) { return -u[0] * u[0]; };
  GaResult r = MaximiseGa(f, 10, 0.3, {}, o);
  EXPECT_TRUE(r.time_budget_hit);
  EXPECT_GT(r.evaluations, 10);
}

}  // namespace
}  // namespace meshsense::planning
