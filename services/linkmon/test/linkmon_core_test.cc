// The link monitor's inputs (linkmon_core.h): per-link delivery from heartbeat sequence numbers,
// the (distance, delivered) observations for the link-model fit, validation and this node's
// position.
#include <cmath>

#include <gtest/gtest.h>

#include "services/linkmon/linkmon_core.h"

namespace meshsense::linkmon {
namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'800'000'000 * kS;

msg::Heartbeat Beat(uint32_t node, uint32_t seq, int64_t stamp_ns, float x, float y) {
  msg::Heartbeat h;
  h.node_id(node);
  h.seq(seq);
  h.stamp_ns(stamp_ns);
  h.x_m(x);
  h.y_m(y);
  h.z_m(100);
  h.period_ms(200);
  return h;
}

LinkmonOptions Ground(bool fit) {
  LinkmonOptions o;
  o.node_id = 0;
  o.fit = fit;
  o.limits.vehicles = {1, 2, 3};
  return o;
}

TEST(LinkmonCore, DeliveryAndLossesFromHeartbeatSequenceNumbers) {
  Health h;
  LinkmonCore core(Ground(/*fit=*/true), h);
  // Node 2 sends seqs 1..10 every 0.2 s from 300 m away; 4 and 7 are lost.
  for (uint32_t seq = 1; seq <= 10; ++seq) {
    if (seq == 4 || seq == 7) continue;
    const int64_t t = kT0 + seq * kS / 5;
    core.OnHeartbeat(Beat(2, seq, t, 300, 0), t);
  }
  ASSERT_EQ(core.links().size(), 1u);
  const auto& link = core.links().at(2);
  EXPECT_EQ(link.received_total(), 8u);
  EXPECT_EQ(link.lost_total(), 2u);
  EXPECT_EQ(h.Value("heartbeats_received"), 8u);
  EXPECT_EQ(h.Value("heartbeats_lost"), 2u);
  // The ground station's configured position (0, 0, 2) to the sender (300, 0, 100).
  EXPECT_NEAR(link.last_distance_m(), std::hypot(300.0, 98.0), 1e-3);
  // One fit observation per heartbeat sent (seqs 1..10): 10 trials, 8 delivered.
  EXPECT_EQ(core.observations().total(), 10u);
  EXPECT_EQ(core.observations().delivered(), 8u);
}

TEST(LinkmonCore, OwnUnknownAndMalformedHeartbeatsAreNotLinks) {
  Health h;
  LinkmonCore core(Ground(/*fit=*/false), h);
  core.OnHeartbeat(Beat(0, 1, kT0, 0, 0), kT0);   // its own
  core.OnHeartbeat(Beat(9, 1, kT0, 10, 0), kT0);  // not in the mission
  msg::Heartbeat bad = Beat(1, 1, kT0, NAN, 0);
  core.OnHeartbeat(bad, kT0);
  core.OnHeartbeat(Beat(1, 1, kT0 - 7200 * kS, 10, 0), kT0);  // two hours old
  EXPECT_TRUE(core.links().empty());
  EXPECT_EQ(h.Value("heartbeats_received"), 0u);
  EXPECT_EQ(h.Value("rejected_heartbeat_node"), 1u);
  EXPECT_EQ(h.Value("rejected_heartbeat_value"), 1u);
  EXPECT_EQ(h.Value("rejected_heartbeat_stamp"), 1u);
  EXPECT_EQ(core.observations().total(), 0u);  // fit off
}

TEST(LinkmonCore, AnAircraftMeasuresFromItsOwnVehicleState) {
  Health h;
  LinkmonOptions o = Ground(false);
  o.node_id = 1;
  o.vehicle_id = 1;
  LinkmonCore core(o, h);
  EXPECT_EQ(core.Position(), o.static_position);  // no telemetry yet
  msg::VehicleState other;
  other.vehicle_id(2);
  other.stamp_ns(kT0);
  other.x_m(500);
  other.z_m(100);
  other.speed_mps(18);
  core.OnVehicleState(other, kT0);
  EXPECT_EQ(core.Position(), o.static_position);  // another aircraft's state
  msg::VehicleState own = other;
  own.vehicle_id(1);
  own.x_m(-40);
  core.OnVehicleState(own, kT0);
  EXPECT_EQ(core.Position(), Eigen::Vector3d(-40, 0, 100));
  core.OnHeartbeat(Beat(0, 1, kT0, 0, 0), kT0);  // the ground station at (0, 0, 100)
  EXPECT_NEAR(core.links().at(0).last_distance_m(), 40.0, 1e-3);
}

}  // namespace
}  // namespace meshsense::linkmon
