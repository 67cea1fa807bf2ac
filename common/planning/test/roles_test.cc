#include "common/planning/roles.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace meshsense::planning {
namespace {

TargetPrior Target(double x, double y, double sigma) {
  TargetPrior t;
  t.mean = Vec4(x, y, 11.5, 3.5);
  t.cov = Vec4(sigma * sigma, sigma * sigma, 1e-7, 2e-4).asDiagonal();
  return t;
}

int Count(const Formation& f, Role r) {
  return static_cast<int>(std::count_if(f.vehicle.begin(), f.vehicle.end(),
                                        [r](const RoleSlot& s) { return s.role == r; }));
}

const Vec3 kBase(0, 0, 2);
const models::LinkModel kLink = models::LinkModel::Thesis();

TEST(Roles, ChainDeliveryGrowsWithRelaysUpToAPoint) {
  // 1550 m: nothing gets through directly, a chain of three relays delivers some.
  EXPECT_EQ(ChainDelivery(kLink, 1550, 0, 100, 2), 0.0);
  EXPECT_GT(ChainDelivery(kLink, 1550, 3, 100, 2), 0.1);
  EXPECT_GT(ChainDelivery(kLink, 1550, 3, 100, 2), ChainDelivery(kLink, 1550, 2, 100, 2));
  // Short hops cost the offset every time: too many relays deliver less.
  EXPECT_LT(ChainDelivery(kLink, 300, 6, 100, 2), ChainDelivery(kLink, 300, 0, 100, 2));
}

TEST(Roles, FourAircraftFarTargetFormAChain) {
  // Thesis Fig. 6.21: one emitter 1700 m out, four aircraft at the base.
  const std::vector<Vec3> v = {{0, 0, 100}, {-50, 30, 110}, {50, -30, 120}, {0, 60, 130}};
  const Formation f = AssignRoles(kBase, kLink, v, {Target(1500, 800, 300)}, RoleOptions{});
  ASSERT_EQ(f.vehicle.size(), 4u);
  EXPECT_EQ(Count(f, Role::kSensor), 1);
  EXPECT_EQ(Count(f, Role::kRelay), 3);
  EXPECT_GT(f.delivery[0], 0.1);
  // Relays evenly spaced on the line to the sensing point, 1 nearest the base.
  std::vector<double> relay_range(4, 0);
  for (const auto& s : f.vehicle)
    if (s.role == Role::kRelay) relay_range[s.relay_index] = s.goal.norm();
  EXPECT_LT(relay_range[1], relay_range[2]);
  EXPECT_LT(relay_range[2], relay_range[3]);
  EXPECT_NEAR(relay_range[2] - relay_range[1], relay_range[3] - relay_range[2], 1e-6);
}

TEST(Roles, TwoFarTargetsOneAtATimeThenTheOther) {
  // default.yaml: three aircraft, two emitters ~1150 m out in different directions. A chain of
  // three to one of them delivers far more than splitting the team, so the team goes to one
  // (the same for both: the first); once that one is localised, all go to the other.
  const std::vector<Vec3> v = {{0, 0, 100}, {-60, 40, 110}, {60, -40, 120}};
  const Formation a = AssignRoles(kBase, kLink, v,
                                  {Target(1000, 600, 300), Target(-300, 1100, 300)}, RoleOptions{});
  const int n0 = a.sensors[0] + a.relays[0], n1 = a.sensors[1] + a.relays[1];
  EXPECT_TRUE((n0 == 3 && n1 == 0) || (n0 == 0 && n1 == 3)) << n0 << " and " << n1;
  EXPECT_GT(a.delivery[n0 == 3 ? 0 : 1], 0.3);
  const int first = a.sensors[0] > 0 ? 0 : 1;
  std::vector<TargetPrior> t = {Target(1000, 600, 300), Target(-300, 1100, 300)};
  t[first] = Target(t[first].mean[0], t[first].mean[1], 8);
  const Formation b = AssignRoles(kBase, kLink, v, t, RoleOptions{}, &a);
  EXPECT_EQ(b.sensors[first] + b.relays[first], 0);
  EXPECT_EQ(b.sensors[1 - first] + b.relays[1 - first], 3);
}

TEST(Roles, HysteresisKeepsANearlyAsGoodAllocation) {
  const std::vector<Vec3> v = {{0, 0, 100}, {10, 0, 100}};
  const std::vector<TargetPrior> t = {Target(700, 0, 100), Target(-700, 0, 100)};
  const Formation a = AssignRoles(kBase, kLink, v, t, RoleOptions{});
  // The mirror image of a's allocation is exactly as good: with hysteresis it is kept.
  Formation mirrored = a;
  std::swap(mirrored.sensors[0], mirrored.sensors[1]);
  std::swap(mirrored.relays[0], mirrored.relays[1]);
  const Formation b = AssignRoles(kBase, kLink, v, t, RoleOptions{}, &mirrored);
  EXPECT_EQ(b.sensors, mirrored.sensors);
  EXPECT_EQ(b.relays, mirrored.relays);
  RoleOptions none;
  none.keep_margin = 0;
  // A clearly better allocation replaces a bad previous one.
  Formation bad = a;
  bad.sensors = {0, 0};
  bad.relays = {0, 0};
  bad.sensors[0] = 2;
  const std::vector<TargetPrior> t2 = {Target(700, 0, 5), Target(-700, 0, 300)};
  const Formation c = AssignRoles(kBase, kLink, v, t2, none, &bad);
  EXPECT_EQ(c.sensors[0] + c.relays[0], 0);
}

TEST(Roles, AssignmentMinimisesTheTotalDistance) {
  // Closest pair first would give row 1 column 0 (1) and row 0 column 1 (10): total 11.
  const std::vector<std::vector<double>> c = {{2, 10}, {1, 3}};
  EXPECT_EQ(MinCostAssignment(c), (std::vector<int>{0, 1}));
  const std::vector<std::vector<double>> d = {{4, 1, 3}, {2, 0, 5}, {3, 2, 2}};
  EXPECT_EQ(MinCostAssignment(d), (std::vector<int>{1, 0, 2}));
}

TEST(Roles, EachAircraftTakesTheSlotItReachesBest) {
  // An aircraft already out near the target senses; the one near the base relays (closest pair
  // first would give the relay slot to the aircraft that is out, as it is a little nearer).
  const std::vector<Vec3> v = {{100, 0, 100}, {700, 0, 100}};
  const Formation f = AssignRoles(kBase, kLink, v, {Target(1100, 0, 300)}, RoleOptions{});
  ASSERT_EQ(f.vehicle.size(), 2u);
  EXPECT_EQ(f.vehicle[1].role, Role::kSensor);
  EXPECT_EQ(f.vehicle[0].role, Role::kRelay);
}

TEST(Roles, EmptyInputsGiveNoFormation) {
  EXPECT_TRUE(AssignRoles(kBase, kLink, {}, {Target(1, 1, 1)}, RoleOptions{}).Empty());
  EXPECT_TRUE(AssignRoles(kBase, kLink, {{0, 0, 100}}, {}, RoleOptions{}).Empty());
}

}  // namespace
}  // namespace meshsense::planning
