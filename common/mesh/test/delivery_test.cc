#include "common/mesh/delivery.h"

#include <vector>

#include <gtest/gtest.h>

namespace meshsense::mesh {
namespace {

constexpr int64_t kSec = 1'000'000'000;

TEST(DeliveryTracker, RatioFromSequenceGaps) {
  DeliveryTracker t(10.0);
  const Eigen::Vector3d me(0, 0, 2);
  std::vector<std::pair<double, bool>> trials;
  auto sink = [&](double d, bool ok) { trials.emplace_back(d, ok); };
  // Heartbeats 1..10 at 1 Hz; 4, 5 and 8 lost. Sender flies from 100 m to 1000 m North.
  for (uint32_t s = 1; s <= 10; ++s) {
    if (s == 4 || s == 5 || s == 8) continue;
    t.Receive(s, s * kSec, Eigen::Vector3d(100.0 * s, 0, 2), me, sink);
  }
  EXPECT_EQ(t.received_total(), 7u);
  EXPECT_EQ(t.lost_total(), 3u);
  EXPECT_NEAR(t.Ratio(10 * kSec, kSec), 0.7, 1e-12);
  ASSERT_EQ(trials.size(), 10u);
  // The lost heartbeat 4 is interpolated between 3 (300 m) and 6 (600 m): 400 m.
  EXPECT_FALSE(trials[3].second);
  EXPECT_NEAR(trials[3].first, 400.0, 1e-9);
  EXPECT_NEAR(trials[4].first, 500.0, 1e-9);
  // Silence: after the window passes with nothing, the ratio falls to 0.
  EXPECT_EQ(t.Ratio(25 * kSec, kSec), 0.0);
}

TEST(DeliveryTracker, OverdueHeartbeatsCountAsMissing) {
  DeliveryTracker t(10.0);
  for (uint32_t s = 1; s <= 5; ++s)
    t.Receive(s, s * kSec, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(t.Ratio(5 * kSec, kSec), 1.0, 1e-12);
  // 5 s later nothing new: 5 received of 10 expected.
  EXPECT_NEAR(t.Ratio(10 * kSec, kSec), 0.5, 1e-12);
}

TEST(DeliveryTracker, RestartAndDuplicates) {
  DeliveryTracker t(10.0);
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  t.Receive(100, 1 * kSec, z, z);
  t.Receive(100, 1 * kSec, z, z);  // duplicate ignored
  EXPECT_EQ(t.received_total(), 1u);
  t.Receive(1, 2 * kSec, z, z);  // sender restarted: no gap counted
  EXPECT_EQ(t.lost_total(), 0u);
  EXPECT_NEAR(t.Ratio(2 * kSec, kSec), 1.0, 1e-12);
}

}  // namespace
}  // namespace meshsense::mesh
