#include "common/mesh/routing.h"

#include <gtest/gtest.h>

namespace meshsense::mesh {
namespace {

// Base and four aircraft on a line, 400 m apart: only neighbours reach each other.
std::vector<MeshPosition> Chain() {
  std::vector<MeshPosition> p = {{0, {0, 0, 2}}};
  for (uint32_t k = 1; k <= 4; ++k) p.push_back({k, {400.0 * k, 0, 100}});
  return p;
}

std::vector<uint32_t> Ids(const std::vector<MeshPosition>& p) {
  std::vector<uint32_t> ids;
  for (const auto& n : p) ids.push_back(n.node_id);
  return ids;
}

TEST(LinkBetas, SymmetricFromTheModel) {
  const auto link = models::LinkModel::Thesis();
  const auto p = Chain();
  const Eigen::MatrixXd b = LinkBetas(p, link);
  ASSERT_EQ(b.rows(), 5);
  EXPECT_EQ(b(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(b(1, 2), b(2, 1));
  EXPECT_DOUBLE_EQ(b(1, 2), link.Beta((p[1].position - p[2].position).norm()));
  EXPECT_EQ(b(0, 2), 0.0);  // 800 m: out of range
}

TEST(MeshRouter, ChainRoutesHopByHopBothWays) {
  const auto p = Chain();
  const Eigen::MatrixXd b = LinkBetas(p, models::LinkModel::Thesis());
  MeshRouter r(Ids(p));
  EXPECT_EQ(r.Update(b), 20);  // every next hop is new on the first update
  EXPECT_EQ(r.Route(4, 0), (std::vector<uint32_t>{4, 3, 2, 1, 0}));
  EXPECT_EQ(r.Route(0, 4), (std::vector<uint32_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(r.Route(2, 3), (std::vector<uint32_t>{2, 3}));
  EXPECT_EQ(r.NextHop(4, 0), 3u);
  EXPECT_EQ(r.NextHop(1, 0), 0u);
  EXPECT_EQ(r.Hops(4, 0), 4);
  EXPECT_NEAR(r.RouteDelivery(4, 0), b(4, 3) * b(3, 2) * b(2, 1) * b(1, 0), 1e-12);
  EXPECT_GT(r.RouteDelivery(4, 0), 0.0);
  EXPECT_EQ(r.Update(b), 0);  // nothing moved
  EXPECT_EQ(r.changes(), 0u);
}

TEST(MeshRouter, DirectOnlyNeverRelays) {
  const auto p = Chain();
  const Eigen::MatrixXd b = LinkBetas(p, models::LinkModel::Thesis());
  MeshRouter r(Ids(p), {.multihop = false});
  r.Update(b);
  EXPECT_EQ(r.Route(4, 0), (std::vector<uint32_t>{4, 0}));
  EXPECT_EQ(r.NextHop(4, 0), 0u);
  EXPECT_EQ(r.RouteDelivery(4, 0), 0.0);
  EXPECT_DOUBLE_EQ(r.RouteDelivery(1, 0), b(1, 0));
}

// Base 0 and aircraft 3 out of direct range, two candidate relays 1 and 2 of equal quality.
Eigen::MatrixXd TwoRelays(double via1, double via2) {
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(4, 4);
  auto set = [&](int i, int j, double v) { b(i, j) = b(j, i) = v; };
  set(0, 1, via1);
  set(1, 3, via1);
  set(0, 2, via2);
  set(2, 3, via2);
  return b;
}

TEST(MeshRouter, HysteresisKeepsANearlyAsGoodRouteAndLeavesAWorseOne) {
  MeshRouter r({0, 1, 2, 3}, {.hysteresis = 0.1});
  r.Update(TwoRelays(0.8, 0.7));
  ASSERT_EQ(r.NextHop(3, 0), 1u);
  // Relay 2 is now slightly better (0.81^2 vs 0.8^2: 2.5%): within the hysteresis, no flap.
  EXPECT_EQ(r.Update(TwoRelays(0.8, 0.81)), 0);
  EXPECT_EQ(r.NextHop(3, 0), 1u);
  // Much better (0.95^2 vs 0.8^2: 29%): switch, both ways.
  EXPECT_GT(r.Update(TwoRelays(0.8, 0.95)), 0);
  EXPECT_EQ(r.NextHop(3, 0), 2u);
  EXPECT_EQ(r.NextHop(0, 3), 2u);
  EXPECT_GT(r.changes(), 0u);
  // The relay in use loses its link: leave it at once, whatever the hysteresis.
  r.Update(TwoRelays(0.9, 0.0));
  EXPECT_EQ(r.NextHop(3, 0), 1u);
  EXPECT_NEAR(r.RouteDelivery(3, 0), 0.81, 1e-12);
}

TEST(MeshRouter, HopPenaltyPrefersFewerHops) {
  // 0-1-2 chain with perfect links, and a direct 0-2 link of 0.9.
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3, 3);
  b(0, 1) = b(1, 0) = b(1, 2) = b(2, 1) = 1.0;
  b(0, 2) = b(2, 0) = 0.9;
  MeshRouter plain({0, 1, 2});
  plain.Update(b);
  EXPECT_EQ(plain.Route(2, 0), (std::vector<uint32_t>{2, 1, 0}));
  MeshRouter batman({0, 1, 2}, {.hop_penalty = 30.0 / 255.0});
  batman.Update(b);
  EXPECT_EQ(batman.Route(2, 0), (std::vector<uint32_t>{2, 0}));
}

TEST(MeshRouter, UnreachableFallsBackToTheDirectLink) {
  MeshRouter r({0, 1, 2});
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3, 3);
  b(0, 1) = b(1, 0) = 0.9;
  r.Update(b);
  EXPECT_EQ(r.Route(2, 0), (std::vector<uint32_t>{2, 0}));
  EXPECT_EQ(r.RouteDelivery(2, 0), 0.0);
  EXPECT_THROW(r.Update(Eigen::MatrixXd::Zero(2, 2)), std::invalid_argument);
}

}  // namespace
}  // namespace meshsense::mesh
