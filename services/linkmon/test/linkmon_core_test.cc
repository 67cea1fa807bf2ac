// The link monitor's inputs (linkmon_core.h): per-link delivery from heartbeat sequence numbers,
// the (distance, delivered) observations for the link-model fit, validation and this node's
// position. Only heartbeats that crossed one hop are observations of the link model.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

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

TEST(LinkmonCore, RelayedHeartbeatsAreNotLinkObservations) {
  Health h;
  LinkmonCore core(Ground(/*fit=*/true), h);
  // Node 1 at 400 m, node 2 at 800 m on the same line: node 2's heartbeats may have come through
  // node 1 (both hops shorter than 800 m); node 1's cannot have come through node 2.
  for (uint32_t seq = 1; seq <= 5; ++seq) {
    const int64_t t = kT0 + seq * kS;
    core.OnHeartbeat(Beat(1, seq, t, 400, 0), t);
    core.OnHeartbeat(Beat(2, seq, t, 800, 0), t);
  }
  EXPECT_TRUE(core.CertainlyDirect(1, kT0 + 5 * kS));
  EXPECT_FALSE(core.CertainlyDirect(2, kT0 + 5 * kS));
  EXPECT_FALSE(core.CertainlyDirect(3, kT0 + 5 * kS));  // never heard
  EXPECT_EQ(core.observations().total(), 5u);           // node 1's only
  EXPECT_EQ(h.Value("fit_relayed_heartbeats"), 5u);
  EXPECT_EQ(core.links().at(2).received_total(), 5u);  // still a link the status reports

  // Node 1 off to the side, 894 m from node 2: no route through it can beat the direct link. Node
  // 2's heartbeats lost since its last arrival (when it may have been relayed) would count with
  // this one, so it is the next that counts.
  const int64_t t6 = kT0 + 6 * kS;
  core.OnHeartbeat(Beat(1, 6, t6, 0, -400), t6);
  core.OnHeartbeat(Beat(2, 6, t6, 800, 0), t6);
  EXPECT_TRUE(core.CertainlyDirect(2, t6));
  EXPECT_EQ(core.observations().total(), 6u);
  EXPECT_EQ(h.Value("fit_relayed_heartbeats"), 6u);

  // Node 1 back on the line, then silent: after the window nobody heard can have relayed node 2.
  const int64_t t7 = kT0 + 7 * kS;
  core.OnHeartbeat(Beat(1, 7, t7, 400, 0), t7);
  EXPECT_FALSE(core.CertainlyDirect(2, t7));
  const int64_t later = kT0 + 30 * kS;
  core.OnHeartbeat(Beat(2, 7, later, 800, 0), later);
  EXPECT_TRUE(core.CertainlyDirect(2, later));
  EXPECT_EQ(core.observations().total(), 8u);
  EXPECT_EQ(h.Value("fit_relayed_heartbeats"), 6u);
}

// The emulated mesh's situation: a far aircraft's heartbeats reach the ground over the relays
// whenever they deliver better than its direct link. Fitting every heartbeat as if it had crossed
// one link at the sender's distance finds links that reach far beyond the truth; counting only
// the heartbeats that cannot have been relayed recovers the truth.
TEST(LinkmonCore, AFitOverARelayingMeshRecoversTheLinkModel) {
  const models::LinkModel truth = models::LinkModel::Erfc(461, 195, 0.085);
  Health h;
  LinkmonCore core(Ground(/*fit=*/true), h);
  mesh::LinkObservations every;  // every heartbeat at the sender's distance, as if direct
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d ground = Ground(true).static_position;
  std::vector<uint32_t> seq(4, 0);
  for (int step = 0; step < 6000; ++step) {
    const int64_t t = kT0 + step * kS / 5;
    // Two aircraft orbit 250 and 600 m out; the third flies out to 1500 m and back every 120 s.
    const double a = step * 0.01, phase = std::abs((step % 600) / 300.0 - 1.0);
    const std::vector<Eigen::Vector3d> pos = {
        ground,
        {250 + 80 * std::cos(a), 80 * std::sin(a), 100},
        {600 + 80 * std::cos(-a), 200 + 80 * std::sin(-a), 110},
        {100 + 1400 * (1.0 - phase), -300 * phase, 120}};
    models::RouteSolver::Result r;
    models::RouteSolver::Solve(pos.data(), 4, truth, &r);
    for (uint32_t n = 1; n <= 3; ++n) {
      ++seq[n];
      const bool arrived = u(rng) < r.beta[n];  // over the route the mesh chose
      every.Add((pos[n] - ground).norm(), arrived);
      if (arrived)
        core.OnHeartbeat(
            Beat(n, seq[n], t, static_cast<float>(pos[n].x()), static_cast<float>(pos[n].y())), t);
    }
  }
  // The deployment's prior (the thesis's model, here the truth).
  const mesh::LinkFit fit = mesh::FitLinkModel(core.observations(), mesh::LinkPrior{}, 200);
  const mesh::LinkFit naive = mesh::FitLinkModel(every, mesh::LinkPrior{}, 200);
  ASSERT_TRUE(fit.ok) << fit.message;
  ASSERT_TRUE(naive.ok) << naive.message;
  std::printf("kept %llu of %llu: center %.1f width %.1f offset %.3f; every: %.1f %.1f %.3f\n",
              static_cast<unsigned long long>(core.observations().total()),
              static_cast<unsigned long long>(every.total()), fit.model.center_m, fit.model.width_m,
              fit.model.offset, naive.model.center_m, naive.model.width_m, naive.model.offset);
  // The kept heartbeats were heard 190-350 m out (beyond, a relay was always nearer both ends):
  // each distance bin there delivered what the truth says, and the fit follows them.
  for (int b = 0; b < mesh::LinkObservations::kBins; ++b) {
    const double n = core.observations().sent(b);
    if (n < 250) continue;
    const double d = mesh::LinkObservations::BinCenter(b);
    EXPECT_NEAR(core.observations().got(b) / n, truth.Beta(d), 3.0 * std::sqrt(0.25 / n)) << d;
    EXPECT_NEAR(fit.model.Beta(d), truth.Beta(d), 0.03) << d << " m";
  }
  // Beyond them the fit is the prior's and the data's extrapolation; the naive fit is far more
  // optimistic than either.
  for (double d : {600.0, 900.0}) EXPECT_GT(naive.model.Beta(d) - truth.Beta(d), 0.15) << d << " m";
  // With a prior far off, the kept heartbeats still pull the fit to the truth where they were
  // heard, and the fit errs far less than the naive one beyond.
  mesh::LinkPrior off;
  off.mean = models::LinkModel::Erfc(600, 300, 0.05);
  const mesh::LinkFit fit_off = mesh::FitLinkModel(core.observations(), off, 200);
  const mesh::LinkFit naive_off = mesh::FitLinkModel(every, off, 200);
  ASSERT_TRUE(fit_off.ok && naive_off.ok);
  for (double d : {200.0, 300.0}) EXPECT_NEAR(fit_off.model.Beta(d), truth.Beta(d), 0.03) << d;
  for (double d : {600.0, 900.0})
    EXPECT_LT(std::abs(fit_off.model.Beta(d) - truth.Beta(d)),
              0.5 * std::abs(naive_off.model.Beta(d) - truth.Beta(d)))
        << d << " m";
}
}  // namespace
}  // namespace meshsense::linkmon
