#include "common/util/clock.h"

#include <gtest/gtest.h>

namespace meshsense {
namespace {

TEST(SystemClock, TracksTheWallClock) {
  SystemClock c;
  const int64_t before = WallNowNs();
  const int64_t now = c.NowNs();
  const int64_t after = WallNowNs();
  EXPECT_LE(before, now);
  EXPECT_LE(now, after);
  EXPECT_TRUE(c.Valid());
  EXPECT_DOUBLE_EQ(c.Speed(), 1.0);
  EXPECT_EQ(c.ToWall(1'000'000'000).count(), 1'000'000'000);
}

TEST(FollowedClock, InvalidUntilTheFirstSample) {
  FollowedClock c;
  EXPECT_FALSE(c.Valid());
  EXPECT_EQ(c.NowAt(123), 0);
  c.Update(5'000'000'000, 1.0, true, 1'000);
  EXPECT_TRUE(c.Valid());
}

TEST(FollowedClock, ExtrapolatesAtTheSpeedFactor) {
  FollowedClock c;
  const int64_t sim0 = 1'700'000'000'000'000'000;
  c.Update(sim0, 10.0, true, /*steady_ns=*/2'000'000'000);
  // 0.5 s of wall time at 10x is 5 s of sim time.
  EXPECT_EQ(c.NowAt(2'500'000'000), sim0 + 5'000'000'000);
  EXPECT_DOUBLE_EQ(c.Speed(), 10.0);
  EXPECT_EQ(c.ToWall(5'000'000'000).count(), 500'000'000);
  // A new sample re-anchors the extrapolation.
  c.Update(sim0 + 6'000'000'000, 10.0, true, 2'600'000'000);
  EXPECT_EQ(c.NowAt(2'700'000'000), sim0 + 7'000'000'000);
}

TEST(FollowedClock, HoldsWhenPausedAndNeverRunsBackwards) {
  FollowedClock c;
  c.Update(1'000'000'000, 2.0, true, 0);
  EXPECT_EQ(c.NowAt(1'000'000'000), 3'000'000'000);
  // A sample that would step back (sim behind our extrapolation) holds time instead.
  c.Update(2'500'000'000, 2.0, true, 1'000'000'000);
  EXPECT_EQ(c.NowAt(1'000'000'000), 3'000'000'000);
  EXPECT_EQ(c.NowAt(1'500'000'000), 3'500'000'000);
  // Paused: time stands still.
  c.Update(4'000'000'000, 2.0, false, 1'600'000'000);
  EXPECT_EQ(c.NowAt(1'600'000'000), 4'000'000'000);
  EXPECT_EQ(c.NowAt(9'000'000'000), 4'000'000'000);
}

}  // namespace
}  // namespace meshsense
