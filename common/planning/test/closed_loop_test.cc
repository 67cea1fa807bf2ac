#include "common/planning/closed_loop.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/lab/loop_experiments.h"

namespace meshsense::planning {
namespace {

ClosedLoopConfig Short(ClosedLoopConfig c) {
  c.duration_s = 30;
  c.planner.ga.max_evaluations = 300;
  return c;
}

TEST(ClosedLoop, DeterministicForASeed) {
  const ClosedLoopConfig c = Short(PlanningGainConfig(/*seed=*/3, /*planned=*/true));
  const ClosedLoopResult a = RunClosedLoop(c), b = RunClosedLoop(c);
  ASSERT_EQ(a.t_s.size(), 31u);
  EXPECT_EQ(a.error_m, b.error_m);
  EXPECT_EQ(a.delivered, b.delivered);
  EXPECT_EQ(a.epochs, 6);  // plan 10 s, fly 5 s, replan
  EXPECT_GT(a.planner_evaluations, 0);
  EXPECT_LE(a.planner_evaluations, 6 * 300);
  EXPECT_EQ(a.filter_errors, 0);
}

TEST(ClosedLoop, CountsAndLossFollowTheNetwork) {
  ClosedLoopConfig c = Short(PlanningGainConfig(4, true));
  c.network = Comm::kPerfect;
  c.shadow_sigma_db = 0;
  const ClosedLoopResult perfect = RunClosedLoop(c);
  EXPECT_GT(perfect.produced, 100);  // 5 Hz for 30 s within the listening radius
  EXPECT_EQ(perfect.delivered, perfect.produced);
  EXPECT_NEAR(perfect.delivered_mi, perfect.all_mi, 1e-9);
  EXPECT_LT(perfect.final_error_m[0], perfect.error_m[0][0]);  // it learns
  // Out of range of the base: nothing arrives, the base's estimate never moves.
  c.network = Comm::kDirect;
  c.planning.base = Vec3(5000, 0, 2);
  const ClosedLoopResult lost = RunClosedLoop(c);
  EXPECT_GT(lost.produced, 0);
  EXPECT_EQ(lost.delivered, 0);
  EXPECT_EQ(lost.final_error_m[0], lost.error_m[0][0]);
  EXPECT_LT(lost.delivered_mi, lost.all_mi);
}

TEST(ClosedLoop, ScriptedFlightsIgnoreThePlanner) {
  const ClosedLoopConfig c = Short(PlanningGainConfig(5, /*planned=*/false));
  const ClosedLoopResult r = RunClosedLoop(c);
  EXPECT_EQ(r.epochs, 0);
  EXPECT_EQ(r.planner_evaluations, 0);
  EXPECT_TRUE(std::isfinite(r.RmsUntil(30)));
}

TEST(ClosedLoop, InvalidInputGivesAnEmptyResult) {
  ClosedLoopConfig c = PlanningGainConfig(1, true);
  c.initial_means.clear();
  EXPECT_TRUE(RunClosedLoop(c).t_s.empty());
  c = PlanningGainConfig(1, true);
  c.initial_cov(0, 0) = -1;
  EXPECT_TRUE(RunClosedLoop(c).t_s.empty());
}

}  // namespace
}  // namespace meshsense::planning
