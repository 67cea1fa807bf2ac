// Identity bound to payload (docs/topics.md, "Who may publish what"): aircraft 2 publishes Plan,
// VehicleState, MeasurementBatch, Heartbeat and BackfillRequest for aircraft 1, from its own
// partition n2, at real meshsense-fusion (ground), -ingest and -planner (aircraft 1) processes
// while aircraft 1 flies. Nothing of it is accepted (every service counts it as
// rejected_foreign) and aircraft 1's data arrives whole and unchanged. Built twice: without
// security (partitions alone, label integration) and with the mission PKI of
// deploy/security/make-pki, aircraft 2 holding valid certificates (MESHSENSE_IDENTITY_SECURE,
// label security).

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <set>

#include <gtest/gtest.h>

#include "tests/integration/datapath/datapath_harness.h"

namespace meshsense::testing {
namespace {

#ifdef MESHSENSE_IDENTITY_SECURE
constexpr bool kSecure = true;
#else
constexpr bool kSecure = false;
#endif

constexpr float kSpoofRssi = -1.25f;  // no real measurement has it
constexpr double kSpoofX = 4321.0;    // nor this position

std::string MakePki() {
  if (!kSecure) return "";
  const std::string pki = MakeTempDir("idpki") + "/mission";
  const std::string tool = SourceDir() + "/deploy/security/make-pki";
  if (std::system((tool + " init " + pki + " --nodes '0 1 2' >/dev/null").c_str()) != 0) return "";
  return pki;
}

TEST(Identity, AircraftTwoCannotSpeakForAircraftOne) {
  const std::string pki = MakePki();
  if (kSecure) {
    ASSERT_FALSE(pki.empty()) << "make-pki failed";
  }
  // The rig's participant is aircraft 2 (its certificate when secured): the spoofer, and the
  // watcher of everyone's ServiceHealth.
  Rig rig("identity", "", "", pki, /*rig_node=*/2);
  const std::string planner_yaml = rig.dir + "/planner.yaml";
  std::ofstream(planner_yaml) << "node_id: 1\n"
                              << rig.Common(1)
                              << "planner:\n  vehicle_id: 1\n  priority: [1, 2]\n"
                                 "  ga: {max_evaluations: 200}\n"
                                 "  search:\n    - {emitter_id: 11, x_m: 100, y_m: -50}\n";
  ServiceProcess planner("planner", planner_yaml);
  ASSERT_TRUE(rig.fusion->Start()) << rig.fusion->Log();
  ASSERT_TRUE(rig.ingest->Start()) << rig.ingest->Log();
  ASSERT_TRUE(planner.Start()) << planner.Log();

  // Aircraft 1 itself (its own participant and certificate) flies and measures.
  dds::Participant aircraft1(NodeOptions(rig.domain, 1, pki));
  Flight flight(aircraft1, 1, {{11, 100.0, -50.0}}, 40.0);
  flight.Start(rig.device);
  HealthWatch health(*rig.participant);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "held") >= 20; }, 30))
      << rig.fusion->Log();

  // Aircraft 2, from its own partition, speaking for aircraft 1 on every per-vehicle topic.
  dds::Participant& a2 = *rig.participant;
  dds::Writer<msg::Plan> plan(a2);
  dds::Writer<msg::VehicleState> state(a2);
  dds::Writer<msg::MeasurementBatch> batch(a2);
  dds::Writer<msg::Heartbeat> heartbeat(a2);
  // BackfillRequest is the ground station's alone: with security, access control refuses aircraft
  // 2 the writer itself (its permissions grant it only to node 0, in n0).
  std::unique_ptr<dds::Writer<msg::BackfillRequest>> request;
  try {
    request = std::make_unique<dds::Writer<msg::BackfillRequest>>(a2);
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(request == nullptr, kSecure);
  const uint64_t ingest_foreign = request ? 2 : 1;
  const uint64_t seen = health.Get("ingest", "last_seq");
  bool counted = false;
  for (int round = 0; round < 40 && !counted; ++round) {
    const int64_t now = WallNowNs();
    msg::Plan p;
    p.vehicle_id(1);
    p.node_id(1);
    p.epoch(static_cast<uint32_t>(now / 5'000'000'000LL) + 1);
    p.start_ns(now + 2'000'000'000LL);
    p.dt_s(1.0);
    p.x0_m(kSpoofX);
    p.speed_mps(18);
    p.altitude_m(100);
    p.turn_rates(std::vector<double>(10, 0.3));
    plan.Write(p);
    msg::VehicleState v;
    v.vehicle_id(1);
    v.node_id(1);
    v.stamp_ns(now);
    v.x_m(kSpoofX);
    v.z_m(100);
    v.speed_mps(18);
    state.Write(v);
    msg::MeasurementBatch b;
    b.vehicle_id(1);
    b.node_id(1);
    b.stamp_ns(now);
    b.request_id(0);
    b.last(true);
    // Seqs aircraft 1 is about to use: held, they would turn its real ones into duplicates.
    for (uint64_t s = seen + 200; s < seen + 224; ++s) {
      msg::RssiSample x;
      x.seq(s);
      x.stamp_ns(now);
      x.emitter_id(11);
      x.rssi_dbm(kSpoofRssi);
      x.pose().x_m(kSpoofX);
      x.pose().z_m(100);
      x.flags(0x03);
      b.samples().push_back(x);
    }
    batch.Write(b);
    msg::Heartbeat h;
    h.node_id(1);
    h.seq(static_cast<uint32_t>(1000 + round));
    h.stamp_ns(now);
    h.x_m(static_cast<float>(kSpoofX));
    h.period_ms(1000);
    heartbeat.Write(h);
    msg::BackfillRequest r;
    r.vehicle_id(1);
    r.node_id(0);
    r.stamp_ns(now);
    r.request_id(77'000 + static_cast<uint32_t>(round));
    msg::SeqRange all;
    all.first(1);
    all.last(10);
    r.missing().push_back(all);
    if (request) request->Write(r);
    // Every service counts what it read: fusion the batch and the heartbeat, ingest the state and
    // the request, the planner the plan and the state.
    counted =
        health.WaitFor(
            "fusion", [](const Counters& c) { return At(c, "rejected_foreign") >= 2; }, 0.25) &&
        health.WaitFor(
            "ingest",
            [&](const Counters& c) { return At(c, "rejected_foreign") >= ingest_foreign; }, 0.25) &&
        health.WaitFor(
            "planner", [](const Counters& c) { return At(c, "rejected_foreign") >= 2; }, 0.25);
  }
  EXPECT_TRUE(counted) << "fusion " << health.Get("fusion", "rejected_foreign") << ", ingest "
                       << health.Get("ingest", "rejected_foreign") << ", planner "
                       << health.Get("planner", "rejected_foreign");

  // Aircraft 1 unaffected: everything it measured is held once, with its own values; ingest never
  // answered aircraft 2's request (request ids 77000+).
  flight.Stop();
  ASSERT_TRUE(health.WaitFor(
      "ingest", [](const Counters& c) { return At(c, "measurements") > 0; }, 10));
  const uint64_t produced = health.Fresh("ingest").at("measurements");
  EXPECT_TRUE(health.WaitFor(
      "fusion", [&](const Counters& c) { return At(c, "held") == produced; }, 30))
      << "fusion holds " << health.Get("fusion", "held") << " of " << produced;
  EXPECT_EQ(health.Get("fusion", "duplicates"), 0u);
  // The planner planned from aircraft 1's own state, not from aircraft 2's (its latest plan is
  // transient local: a late-joining reader gets it).
  dds::Reader<msg::Plan> plans(*rig.participant);
  dds::Waiter plan_wait(plans.data_condition());
  std::optional<msg::Plan> own;
  // Up to 30 s: with DDS Security a late-joining reader first authenticates (a handshake per
  // participant), which took more than 10 s once on a loaded 2-core machine.
  for (int i = 0; i < 150 && !own; ++i) {
    plan_wait.Wait(0.2);
    msg::Plan m;
    dds::Reader<msg::Plan>::SampleInfo info;
    while (plans.Take(m, &info))
      if (m.vehicle_id() == 1 && plans.WriterNode(info) == 1) own = m;
  }
  ASSERT_TRUE(own) << "no plan of aircraft 1's planner";
  EXPECT_GT(std::abs(own->x0_m() - kSpoofX), 1000.0) << "planned from the foreign state";
  EXPECT_EQ(planner.Stop(), 0) << planner.Log();
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  std::set<uint64_t> seqs;
  for (const auto& r : ReadJournal(rig.fusion_journal, io::kFusionJournal)) {
    EXPECT_EQ(r.vehicle_id, 1u);
    EXPECT_NE(r.rssi_dbm, kSpoofRssi) << "seq " << r.seq;
    EXPECT_NE(r.x_m, kSpoofX) << "seq " << r.seq;
    EXPECT_TRUE(seqs.insert(r.seq).second) << "seq " << r.seq << " twice";
  }
  EXPECT_EQ(seqs.size(), produced);
  EXPECT_EQ(ReadJournal(rig.ingest_journal, io::kIngestJournal).size(), produced);
}

}  // namespace
}  // namespace meshsense::testing
