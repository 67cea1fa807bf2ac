// Restart detection from health samples (instance.h).
#include "common/util/instance.h"

#include <gtest/gtest.h>

namespace meshsense {
namespace {

TEST(InstanceCount, OneInstanceWhateverTheDelayOfItsSamples) {
  InstanceCount c;
  EXPECT_TRUE(c.Update(1, 10.0, 100.0));   // started at 90
  EXPECT_FALSE(c.Update(1, 11.0, 101.3));  // 0.3 s late: start 90.3
  EXPECT_FALSE(c.Update(1, 12.0, 102.0));
  EXPECT_FALSE(c.Update(1, 40.0, 130.9));  // a gap of 28 s (samples lost), 0.9 s late
  EXPECT_EQ(c.count, 1u);
}

TEST(InstanceCount, ARestartShowsAsAnotherPidOrUptimeGoingBack) {
  InstanceCount c;
  c.Update(100, 30.0, 30.0);
  EXPECT_TRUE(c.Update(101, 31.0, 31.0));  // another pid, even with uptime going on
  EXPECT_TRUE(c.Update(101, 0.4, 32.0));   // PID namespace: uptime back
  EXPECT_EQ(c.count, 3u);
}

TEST(InstanceCount, ARestartFirstHeardAfterItsUptimePassedTheOldOnes) {
  // Every instance PID 1; the old one ran 15 s and was killed at 15; the new one started at 16
  // and is first heard at 56 (slow rediscovery), uptime 40 > 15: its start (16) gives it away.
  InstanceCount c;
  c.Update(1, 14.0, 14.0);
  c.Update(1, 15.0, 15.0);
  EXPECT_TRUE(c.Update(1, 40.0, 56.0));
  EXPECT_FALSE(c.Update(1, 41.0, 57.0));
  EXPECT_EQ(c.count, 2u);
}

}  // namespace
}  // namespace meshsense
