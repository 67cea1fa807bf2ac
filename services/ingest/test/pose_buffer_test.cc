#include "services/ingest/pose_buffer.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::ingest {
namespace {

constexpr int64_t kS = 1'000'000'000;

PoseState State(int64_t t, double x, double y, double psi, double v = 0, double u = 0) {
  PoseState s;
  s.stamp_ns = t;
  s.pose = {x, y, 100.0, psi};
  s.speed_mps = v;
  s.turn_rate_rps = u;
  return s;
}

TEST(PoseBuffer, InterpolatesBetweenStates) {
  PoseBuffer b;
  ASSERT_EQ(b.Add(State(10 * kS, 0, 0, 0.0)), PoseBuffer::AddResult::kAdded);
  ASSERT_EQ(b.Add(State(11 * kS, 10, 20, 0.2)), PoseBuffer::AddResult::kAdded);
  Pose p;
  ASSERT_TRUE(b.Lookup(10 * kS + kS / 4, kS, &p));
  EXPECT_DOUBLE_EQ(p.x_m, 2.5);
  EXPECT_DOUBLE_EQ(p.y_m, 5.0);
  EXPECT_NEAR(p.psi_rad, 0.05, 1e-12);
}

TEST(PoseBuffer, HeadingInterpolatesAcrossPi) {
  PoseBuffer b;
  b.Add(State(0, 0, 0, M_PI - 0.1));
  b.Add(State(kS, 0, 0, -M_PI + 0.1));
  Pose p;
  ASSERT_TRUE(b.Lookup(kS / 2, kS, &p));
  EXPECT_NEAR(std::abs(p.psi_rad), M_PI, 1e-9);
}

TEST(PoseBuffer, DeadReckonsPastTheNewestState) {
  PoseBuffer b;
  b.Add(State(0, 0, 0, M_PI / 2, /*v=*/10, /*u=*/0));  // flying East at 10 m/s
  Pose p;
  ASSERT_TRUE(b.Lookup(kS / 10, kS / 2, &p));
  EXPECT_NEAR(p.x_m, 0.0, 1e-9);
  EXPECT_NEAR(p.y_m, 1.0, 1e-9);
  EXPECT_FALSE(b.Lookup(kS, kS / 2, &p)) << "beyond the window";
}

TEST(PoseBuffer, NoPoseOutsideTheWindow) {
  PoseBuffer b;
  Pose p;
  EXPECT_FALSE(b.Lookup(0, kS, &p)) << "empty";
  b.Add(State(10 * kS, 1, 2, 0));
  b.Add(State(20 * kS, 3, 4, 0));
  EXPECT_FALSE(b.Lookup(15 * kS, kS, &p)) << "a 10 s gap in telemetry";
  EXPECT_TRUE(b.Lookup(10 * kS + kS / 2, kS, &p));
  EXPECT_FALSE(b.Lookup(8 * kS, kS, &p));
  EXPECT_TRUE(b.Lookup(9 * kS + kS / 2, kS, &p));
  EXPECT_EQ(p.x_m, 1);
}

TEST(PoseBuffer, ExtrapolatesFurtherThanItInterpolates) {
  // A state stream that stalls for a second: dead reckoning past the newest state up to
  // extrapolate_ns, while between states the window still applies.
  PoseBuffer b;
  EXPECT_EQ(b.Add(State(0, 0, 0, 0)), PoseBuffer::AddResult::kAdded);
  EXPECT_EQ(b.Add(State(0, 5, 0, 0)), PoseBuffer::AddResult::kRepeated);
  Pose p;
  EXPECT_FALSE(b.Lookup(kS + kS / 2, kS / 2, &p));  // 1.5 s past the newest, window 0.5 s
  EXPECT_TRUE(b.Lookup(kS + kS / 2, kS / 2, &p, 2 * kS));
  EXPECT_FALSE(b.Lookup(3 * kS, kS / 2, &p, 2 * kS));
  EXPECT_EQ(b.Add(State(4 * kS, 40, 0, 0)), PoseBuffer::AddResult::kAdded);
  EXPECT_FALSE(b.Lookup(2 * kS, kS / 2, &p, 2 * kS));  // between states 2 s from both: none
}

TEST(PoseBuffer, RejectsNonFiniteAndKeepsCapacity) {
  PoseBuffer b(4);
  EXPECT_EQ(b.Add(State(0, NAN, 0, 0)), PoseBuffer::AddResult::kNotFinite);
  for (int i = 0; i < 10; ++i) b.Add(State(i * kS, i, 0, 0));
  EXPECT_EQ(b.size(), 4u);
  // Out of order arrivals are sorted in.
  b.Add(State(8 * kS + kS / 2, 100, 0, 0));
  Pose p;
  ASSERT_TRUE(b.Lookup(8 * kS + kS / 2, 1, &p));
  EXPECT_EQ(p.x_m, 100);
}

}  // namespace
}  // namespace meshsense::ingest
