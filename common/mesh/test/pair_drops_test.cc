#include "common/mesh/pair_drops.h"

#include <gtest/gtest.h>

namespace meshsense::mesh {
namespace {

TEST(PairDrops, MultihopUsesTheRelayDirectDoesNot) {
  const auto link = models::LinkModel::Thesis();
  const std::vector<MeshPosition> nodes = {{0, {0, 0, 2}}, {1, {450, 0, 100}}, {2, {900, 0, 120}}};
  const auto multi = PairDrops(nodes, link, true);
  const auto direct = PairDrops(nodes, link, false);
  ASSERT_EQ(multi.size(), 6u);
  const double b01 = link.Beta((nodes[0].position - nodes[1].position).norm());
  const double b12 = link.Beta((nodes[1].position - nodes[2].position).norm());
  const double b02 = link.Beta((nodes[0].position - nodes[2].position).norm());
  EXPECT_EQ(b02, 0.0);  // 900 m: out of direct range
  EXPECT_NEAR(multi.at({2, 0}), 1 - b01 * b12, 1e-12);
  EXPECT_NEAR(multi.at({0, 2}), 1 - b01 * b12, 1e-12);  // symmetric
  EXPECT_NEAR(direct.at({2, 0}), 1.0, 1e-12);
  EXPECT_NEAR(direct.at({1, 0}), 1 - b01, 1e-12);
  EXPECT_NEAR(multi.at({1, 0}), 1 - b01, 1e-12);
}

}  // namespace
}  // namespace meshsense::mesh
