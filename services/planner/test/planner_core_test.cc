#include "services/planner/planner_core.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::planner {
namespace {

constexpr int64_t kSec = 1'000'000'000;

PlannerConfig Config(uint32_t vehicle) {
  PlannerConfig c;
  c.vehicle_id = vehicle;
  c.priority = {1, 2};
  c.ga.max_evaluations = 400;
  c.ga.population = 10;
  return c;
}

EstimateRecord Emitter(double x, double y) {
  EstimateRecord e;
  e.stamp_ns = 1000 * kSec;
  e.mean = Eigen::Vector4d(x, y, 11.5, 3.5);
  e.cov = Eigen::Vector4d(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  return e;
}

PlanRecord PlanOf(uint32_t vehicle, uint32_t epoch, int64_t start_ns, double rate) {
  PlanRecord p;
  p.vehicle_id = vehicle;
  p.epoch = epoch;
  p.start_ns = start_ns;
  p.start = {100.0 * vehicle, 0, 0};
  p.turn_rates.assign(10, rate);
  return p;
}

TEST(PlanGeometry, PoseAtFollowsTheScheduleAndShiftedRatesPad) {
  PlanRecord p = PlanOf(1, 3, 15 * kSec, 0.1);
  for (int i = 5; i < 10; ++i) p.turn_rates[i] = -0.2;
  // 2.5 s in: 2.5 s at 0.1 rad/s from the start.
  const auto a = PoseAt(p, 15 * kSec + 2500 * int64_t{1'000'000});
  const auto b = models::UnicycleStep(p.start, 0.1, 18, 2.5);
  EXPECT_NEAR(a.x_m, b.x_m, 1e-9);
  EXPECT_NEAR(a.psi_rad, b.psi_rad, 1e-12);
  // After the plan ends the aircraft flies straight.
  const auto end = PoseAt(p, 25 * kSec);
  const auto later = PoseAt(p, 27 * kSec);
  EXPECT_NEAR(later.psi_rad, end.psi_rad, 1e-12);
  EXPECT_NEAR(std::hypot(later.x_m - end.x_m, later.y_m - end.y_m), 36.0, 1e-9);
  // Shifted by one epoch (5 steps): the second half, then straight.
  const auto r = ShiftedRates(p, 20 * kSec, 10, 1.0);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(r[i], -0.2);
  for (int i = 5; i < 10; ++i) EXPECT_EQ(r[i], 0.0);
}

TEST(EpochProtocol, SecondVehicleWaitsForTheFirstPlanThenPlansAtOnce) {
  PlannerCore two(Config(2));
  two.OnEstimate(7, Emitter(300, 200));
  two.OnVehicleState(2, {990 * kSec, {200, 0, 0}, 100, 18});
  two.OnVehicleState(1, {990 * kSec, {100, 0, 0}, 120, 14});
  const uint32_t k = 200;  // epoch start 1000 s
  const int64_t open = two.EpochStartNs(k) - 4 * kSec;
  EXPECT_EQ(two.EpochFor(open), k);
  EXPECT_FALSE(two.Tick(open + 100'000'000).plan) << "vehicle 1's plan for epoch k is not held yet";
  two.OnPlan(PlanOf(1, k, two.EpochStartNs(k), 0.05));
  const auto d = two.Tick(open + 200'000'000);
  ASSERT_TRUE(d.plan);
  EXPECT_EQ(d.why, "all higher-priority plans held");
  EXPECT_EQ(d.missing, 0);
  EXPECT_EQ(d.result.epoch, k);
  EXPECT_EQ(d.result.priority, 2u);
  EXPECT_EQ(d.result.start_ns, two.EpochStartNs(k));
  EXPECT_FALSE(d.result.extrapolated);
  EXPECT_GT(d.result.utility, 0);
  ASSERT_EQ(d.result.turn_rates.size(), 10u);
  for (double u : d.result.turn_rates)
    EXPECT_LE(std::abs(u), models::Airframe::Tempest().omega_max_rps + 1e-12);
  // The plan starts at the predicted state at the epoch start: 10 s straight from the state.
  EXPECT_NEAR(d.result.start.x_m, 200 + 180.0, 1e-6);
  EXPECT_FALSE(two.Tick(open + 300'000'000).plan) << "one plan per epoch";
}

TEST(EpochProtocol, MissingHigherPriorityPlanIsExtrapolatedAtTheDeadline) {
  PlannerCore two(Config(2));
  two.OnEstimate(7, Emitter(300, 200));
  two.OnVehicleState(2, {995 * kSec, {200, 0, 0}, 100, 18});
  two.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 120, 14});
  // Vehicle 1's last plan is for the previous epoch: it went silent.
  two.OnPlan(PlanOf(1, 199, two.EpochStartNs(199), 0.1));
  const uint32_t k = 200;
  const int64_t open = two.EpochStartNs(k) - 4 * kSec;
  EXPECT_FALSE(two.Tick(open + 1 * kSec).plan) << "before vehicle 2's deadline (2 slots)";
  const auto d = two.Tick(open + 1700 * int64_t{1'000'000});
  ASSERT_TRUE(d.plan);
  EXPECT_EQ(d.why, "deadline");
  EXPECT_EQ(d.missing, 1);
  EXPECT_TRUE(d.result.extrapolated);
  // The scenario used vehicle 1's previous plan shifted by one epoch.
  planning::Scenario s;
  planning::Plan start;
  int missing = 0;
  std::string error;
  PlannerCore again(Config(2));
  again.OnEstimate(7, Emitter(300, 200));
  again.OnVehicleState(2, {995 * kSec, {200, 0, 0}, 100, 18});
  again.OnPlan(PlanOf(1, 199, again.EpochStartNs(199), 0.1));
  ASSERT_TRUE(again.BuildScenario(k, &s, &start, &missing, &error)) << error;
  ASSERT_EQ(s.vehicles.size(), 2u);
  const auto expect = PoseAt(PlanOf(1, 199, again.EpochStartNs(199), 0.1), again.EpochStartNs(k));
  EXPECT_NEAR(s.vehicles[0].x_m, expect.x_m, 1e-9);
  EXPECT_NEAR(s.vehicles[0].psi_rad, expect.psi_rad, 1e-12);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(start[0][i], 0.1);
  for (int i = 5; i < 10; ++i) EXPECT_EQ(start[0][i], 0.0);
}

TEST(PlannerState, EmittersTrackedStayBoundedAndTheStalestIsForgotten) {
  PlannerCore core(Config(1));
  for (uint32_t id = 1; id <= 200; ++id) {
    EstimateRecord e = Emitter(10.0 * id, 0);
    e.stamp_ns = (1000 + id) * kSec;
    core.OnEstimate(id, e);
  }
  EXPECT_EQ(core.emitters_tracked(), 64u);
  EXPECT_TRUE(core.tracks_emitter(200));
  EXPECT_FALSE(core.tracks_emitter(1));
  EstimateRecord stale = Emitter(0, 0);
  stale.stamp_ns = 10 * kSec;  // older than everything held: not taken
  core.OnEstimate(500, stale);
  EXPECT_FALSE(core.tracks_emitter(500));
  EXPECT_EQ(core.emitters_tracked(), 64u);
}

TEST(EpochProtocol, UnknownHigherPriorityVehicleIsAssumedAbsent) {
  PlannerCore two(Config(2));
  two.OnEstimate(7, Emitter(300, 200));
  two.OnVehicleState(2, {995 * kSec, {200, 0, 0}, 100, 18});
  planning::Scenario s;
  planning::Plan start;
  int missing = 0;
  std::string error;
  ASSERT_TRUE(two.BuildScenario(200, &s, &start, &missing, &error)) << error;
  EXPECT_EQ(s.vehicles.size(), 1u);  // nothing known of vehicle 1: planning alone
}

TEST(EpochProtocol, FirstVehiclePlansWhenTheWindowOpens) {
  PlannerCore one(Config(1));
  one.OnEstimate(7, Emitter(300, 200));
  one.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 120, 14});
  const int64_t open = one.EpochStartNs(200) - 4 * kSec;
  // Just before the window of epoch 200 opens, epoch 199's is still open (late, within a step).
  const auto late = one.Tick(open - 1);
  ASSERT_TRUE(late.plan);
  EXPECT_EQ(late.result.epoch, 199u);
  const auto d = one.Tick(open);
  EXPECT_EQ(d.result.epoch, 200u);
  ASSERT_TRUE(d.plan);
  EXPECT_EQ(d.result.priority, 1u);
  EXPECT_EQ(d.missing, 0);
}

TEST(EpochProtocol, AutoOrderIsTheSameOnEveryAircraft) {
  PlannerConfig a = Config(1), b = Config(2);
  a.auto_order = b.auto_order = true;
  PlannerCore one(a), two(b);
  for (PlannerCore* c : {&one, &two}) {
    c->OnVehicleState(1, {995 * kSec, {900, 0, 0}, 120, 14});   // far from the base
    c->OnVehicleState(2, {995 * kSec, {150, 50, 0}, 100, 18});  // near the base
  }
  EXPECT_EQ(one.Order(200), (std::vector<uint32_t>{2, 1}));
  EXPECT_EQ(two.Order(200), (std::vector<uint32_t>{2, 1}));
  EXPECT_EQ(two.Position(two.Order(200)), 0);
}

TEST(EpochProtocol, NoEstimatesMeansAGentleOrbit) {
  PlannerCore one(Config(1));
  one.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 120, 14});
  const auto d = one.Tick(one.EpochStartNs(200) - 4 * kSec);
  ASSERT_TRUE(d.plan);
  for (double u : d.result.turn_rates)
    EXPECT_NEAR(u, 0.5 * models::Airframe::Tempest().omega_max_rps, 1e-12);
}

TEST(Roles, TheNearAircraftRelaysForTheFarOne) {
  // One emitter 1100 m out, beyond direct range of the base: the aircraft already out senses, the
  // one near the base becomes its relay, and both compute the same formation.
  auto make = [](uint32_t v) {
    PlannerCore c(Config(v));
    c.OnEstimate(7, Emitter(1100, 0));
    c.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 100, 18});
    c.OnVehicleState(2, {995 * kSec, {700, 0, 0}, 100, 18});
    return c;
  };
  PlannerCore one = make(1), two = make(2);
  const uint32_t k = 200;
  const int64_t open = one.EpochStartNs(k) - 4 * kSec;
  const auto a = one.Tick(open + 100'000'000);
  ASSERT_TRUE(a.plan);
  EXPECT_EQ(a.team, 2);
  EXPECT_EQ(a.role.role, planning::Role::kRelay);
  EXPECT_TRUE(a.result.relay);
  EXPECT_GT(a.role.goal.x(), 200);
  EXPECT_LT(a.role.goal.x(), 800);
  two.OnPlan(a.result);
  const auto b = two.Tick(open + 200'000'000);
  ASSERT_TRUE(b.plan);
  EXPECT_EQ(b.role.role, planning::Role::kSensor);
  EXPECT_FALSE(b.result.relay);
  EXPECT_EQ(b.missing, 0);
  // With roles off the near aircraft heads for the emitter too.
  PlannerConfig off = Config(1);
  off.roles = false;
  PlannerCore solo(off);
  solo.OnEstimate(7, Emitter(1100, 0));
  solo.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 100, 18});
  solo.OnVehicleState(2, {995 * kSec, {700, 0, 0}, 100, 18});
  const auto c = solo.Tick(open + 100'000'000);
  ASSERT_TRUE(c.plan);
  EXPECT_EQ(c.team, 0);
  EXPECT_FALSE(c.result.relay);
}

TEST(Roles, AMissingPlanIsExtrapolatedTowardsThatAircraftsSlot) {
  PlannerCore core(Config(2));
  planning::Scenario s;
  s.dt_s = 1.0;
  s.steps = 10;
  planning::VehicleState v;  // at the origin heading North (x), 18 m/s
  s.vehicles = {v};
  std::vector<double> rates(10, 0.1);
  const Eigen::Vector2d goal(0, 600);  // due East
  core.ExtrapolateTowards(s, 0, 4, goal, &rates);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(rates[i], 0.1) << "the part the old plan covers stays";
  EXPECT_GT(rates[4], 0.0) << "turns right, towards the East";
  planning::Vec3 end[10], straight[10];
  planning::Rollout(v, rates.data(), 10, 1.0, end);
  std::vector<double> old(10, 0.1);
  for (int i = 4; i < 10; ++i) old[i] = 0.0;
  planning::Rollout(v, old.data(), 10, 1.0, straight);
  EXPECT_LT((end[9].head<2>() - goal).norm(), (straight[9].head<2>() - goal).norm());
  // Coverage: a plan of the previous epoch covers 5 of this epoch's 10 steps; none: 0.
  core.OnPlan(PlanOf(1, 199, core.EpochStartNs(199), 0.1));
  EXPECT_EQ(core.CoveredSteps(1, 200), 5);
  EXPECT_EQ(core.CoveredSteps(1, 199), 10);
  EXPECT_EQ(core.CoveredSteps(3, 200), 0);
}

TEST(Roles, TheFormationOfTheAircraftBeforeIsAdopted) {
  // Vehicle 1's plan says vehicle 2 relays at (400, 0); vehicle 2 on its own would sense. It flies
  // vehicle 1's formation, so the whole team flies one formation whatever each one holds.
  PlannerCore two(Config(2));
  two.OnEstimate(7, Emitter(1100, 0));
  two.OnVehicleState(1, {995 * kSec, {100, 0, 0}, 100, 18});
  two.OnVehicleState(2, {995 * kSec, {700, 0, 0}, 100, 18});
  const uint32_t k = 200;
  PlanRecord one = PlanOf(1, k, two.EpochStartNs(k), 0.0);
  one.start = {100, 0, 0};
  PlanRecord::FormationEntry a, b;
  a.vehicle_id = 1;
  a.slot.role = planning::Role::kSensor;
  a.slot.goal = Eigen::Vector2d(950, 0);
  b.vehicle_id = 2;
  b.slot.role = planning::Role::kRelay;
  b.slot.relay_index = 1;
  b.slot.goal = Eigen::Vector2d(400, 0);
  one.formation = {a, b};
  one.shares = {1, 1};
  two.OnPlan(one);
  const auto d = two.Tick(two.EpochStartNs(k) - 4 * kSec + 100'000'000);
  ASSERT_TRUE(d.plan);
  EXPECT_TRUE(d.adopted);
  EXPECT_EQ(d.role.role, planning::Role::kRelay);
  EXPECT_NEAR(d.role.goal.x(), 400, 1e-9);
  ASSERT_EQ(d.result.formation.size(), 2u);
  EXPECT_EQ(d.result.shares, (std::vector<int>{1, 1}));
  // A formation older than two epochs is not adopted: vehicle 2 computes its own (it senses).
  PlannerCore later(Config(2));
  later.OnEstimate(7, Emitter(1100, 0));
  later.OnVehicleState(1, {1005 * kSec, {100, 0, 0}, 100, 18});
  later.OnVehicleState(2, {1005 * kSec, {700, 0, 0}, 100, 18});
  later.OnPlan(one);
  const auto e = later.Tick(later.EpochStartNs(k + 3) - 4 * kSec + 2 * kSec);
  ASSERT_TRUE(e.plan);
  EXPECT_FALSE(e.adopted);
  EXPECT_EQ(e.role.role, planning::Role::kSensor);
}

}  // namespace
}  // namespace meshsense::planner
