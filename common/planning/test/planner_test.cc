#include "common/planning/planner.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/planning/test/test_scenarios.h"
#include "common/planning/utility.h"

namespace meshsense::planning {
namespace {

// Every sequence over {-1, 0, 1}^steps (normalised turn rates).
std::vector<std::vector<double>> Grid(int steps) {
  std::vector<std::vector<double>> out;
  int n = 1;
  for (int t = 0; t < steps; ++t) n *= 3;
  for (int i = 0; i < n; ++i) {
    std::vector<double> c(steps);
    for (int t = 0, k = i; t < steps; ++t, k /= 3) c[t] = (k % 3) - 1.0;
    out.push_back(c);
  }
  return out;
}

TEST(Planner, HierarchicalAtLeastHalfTheBruteForceOptimum) {
  // 3 vehicles, 2 steps of 5 s, inputs in {-w, 0, w}: the joint optimum over 9^3 plans by
  // brute force; direct communication keeps the utility submodular, so J^h >= J^* / 2 (A.4).
  Rng rng(17);
  const auto grid = Grid(2);
  for (int trial = 0; trial < 12; ++trial) {
    Scenario s = test::RandomScenario(&rng, Comm::kDirect, 3, 2, 2, trial % 3 == 2);
    s.dt_s = 5;
    const PlanResult h = PlanHierarchicalDiscrete(s, {0, 1, 2}, grid);
    UtilityEvaluator ev;
    ASSERT_EQ(ev.Init(s), "");
    double best = 0;
    std::vector<double> u(2);
    for (const auto& a : grid)
      for (const auto& b : grid)
        for (const auto& c : grid) {
          const std::vector<double>* abc[3] = {&a, &b, &c};
          for (int n = 0; n < 3; ++n) {
            for (int t = 0; t < 2; ++t) u[t] = (*abc[n])[t] * s.vehicles[n].omega_max_rps;
            ev.SetPlan(n, u.data());
          }
          best = std::max(best, ev.Evaluate());
        }
    ASSERT_GT(best, 0);
    EXPECT_GE(h.utility, 0.5 * best) << "trial " << trial;
    EXPECT_LE(h.utility, best + 1e-12);
  }
}

TEST(Planner, CentralisedIsAtLeastEveryStartAndRefinementNeverLoses) {
  Rng rng(5);
  Scenario s = test::RandomScenario(&rng, Comm::kMultihop, 3, 2, 10, false);
  GaOptions ga;
  ga.max_evaluations = 600;
  const PlanResult given = PlanHierarchical(s, {0, 1, 2}, ga);
  const PlanResult rev = PlanHierarchical(s, {2, 1, 0}, ga);
  EXPECT_NEAR(given.utility, EvaluatePlan(s, given.plan), 1e-12);
  const PlanResult ref = RefineBestResponse(s, given, 2, ga);
  EXPECT_GE(ref.utility, given.utility);
  CentralOptions co;
  co.ga = ga;
  co.max_rounds = 2;
  co.joint_evaluations = 1500;
  const PlanResult c = PlanCentralised(s, {given.plan, rev.plan}, co);
  EXPECT_GE(c.utility, given.utility);
  EXPECT_GE(c.utility, rev.utility);
  EXPECT_NEAR(c.utility, EvaluatePlan(s, c.plan), 1e-12);
  for (size_t n = 0; n < c.plan.size(); ++n)
    for (double u : c.plan[n]) EXPECT_LE(std::abs(u), s.vehicles[n].omega_max_rps + 1e-15);
}

TEST(Planner, HierarchicalIsDeterministic) {
  Rng rng(8);
  Scenario s = test::RandomScenario(&rng, Comm::kDirect, 2, 1, 10, false);
  GaOptions ga;
  ga.max_evaluations = 500;
  ga.seed = 99;
  const PlanResult a = PlanHierarchical(s, {0, 1}, ga);
  const PlanResult b = PlanHierarchical(s, {0, 1}, ga);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_LE(a.evaluations, 1000);  // a budget, not a quota (the polish stops when converged)
  EXPECT_GT(a.evaluations, 500);
}

TEST(Planner, AutoOrderIsNearestToTheBaseFirst) {
  Scenario s;
  s.base = Vec3(0, 0, 2);
  s.vehicles = {VehicleState{900, 0}, VehicleState{300, 0}, VehicleState{0, 600},
                VehicleState{-1200, 0}};
  EXPECT_EQ(AutoOrder(s), (std::vector<int>{1, 2, 0, 3}));
  EXPECT_EQ(OrderFor(s, Ordering::kReverse), (std::vector<int>{3, 2, 1, 0}));
  Ordering o;
  EXPECT_TRUE(ParseOrdering("auto", &o));
  EXPECT_EQ(o, Ordering::kAuto);
  EXPECT_FALSE(ParseOrdering("sideways", &o));
}

}  // namespace
}  // namespace meshsense::planning

namespace meshsense::planning {
namespace {

TEST(Planner, PerVehicleOptimiserHonoursATimeBudget) {
  Rng rng(12);
  Scenario s = test::RandomScenario(&rng, Comm::kMultihop, 2, 2, 30, false);
  UtilityEvaluator ev;
  ASSERT_EQ(ev.Init(s), "");
  GaOptions ga;
  ga.max_evaluations = 0;  // time only
  ga.max_seconds = 0.05;
  const GaResult g = OptimiseSlot(s, &ev, 1, ga);
  EXPECT_GT(g.evaluations, 10);  // no timing assertion: only that it stopped and stayed feasible
  for (double u : g.u) EXPECT_LE(std::abs(u), s.vehicles[1].omega_max_rps);
  EXPECT_GT(g.value, ev.EvaluateCandidate(1, std::vector<double>(30, 0.0).data()) - 1e-12);
}

}  // namespace
}  // namespace meshsense::planning
