// Whole missions over the emulated mesh (network namespaces, packets forwarded hop by hop). A
// two-aircraft mission at 10x: the far emitter of ch. 6.2 is localised, the far aircraft's
// measurements reach the base through the other one while its own link is gone, nothing is lost
// once backfill has run, and the report and pictures are complete. And the epoch protocol under
// 50% and 90% link loss.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string Ip() { return fs::exists("/usr/sbin/ip") ? "/usr/sbin/ip" : "/sbin/ip"; }

bool CanUseNamespaces() {
  if (geteuid() != 0 || !fs::exists(Ip())) return false;
  Process p({Ip(), "netns", "list"});
  return p.Wait(10).value_or(1) == 0;
}

json Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return json();
  return json::parse(in, nullptr, /*allow_exceptions=*/false);
}

bool IsPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig + 1, 3) == "PNG" && fs::file_size(path) > 10000;
}

TEST(Mission, TwoAircraftAtTenTimesOverTheEmulatedMeshConvergeRelayAndLoseNothing) {
  if (!CanUseNamespaces()) GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  const std::string out = MakeTempDir("mission") + "/two-uav";
  Process m({BinDir() + "/meshsense-mission", "run",
             SourceDir() + "/deploy/scenarios/two-uav-far-multihop.yaml", "--out", out, "--speed",
             "10", "--mesh", "netns", "--seed", "1", "--duration", "300"});
  const auto rc = m.Wait(540);
  ASSERT_TRUE(rc.has_value()) << "mission still running after 540 s\n" << m.Stderr();
  ASSERT_EQ(*rc, 0) << m.Stderr();
  const json r = Load(out + "/report.json");
  ASSERT_TRUE(r.is_object()) << "no report.json\n" << m.Stderr();

  // Every key of docs/contracts.md.
  for (const char* k : {"scenario", "duration_s", "mesh", "emitters", "vehicles",
                        "mutual_information", "measurements", "services"})
    EXPECT_TRUE(r.contains(k)) << k;
  EXPECT_EQ(r.value("mesh", ""), "netns");
  EXPECT_EQ(r.value("scenario", ""), "two-uav-far-multihop");
  EXPECT_DOUBLE_EQ(r.value("duration_s", 0.0), 300.0);
  for (const char* k : {"produced", "fused", "lost"}) EXPECT_TRUE(r["measurements"].contains(k));
  for (const char* k : {"processes", "restarts"}) EXPECT_TRUE(r["services"].contains(k));
  ASSERT_EQ(r["vehicles"].size(), 2u);
  for (const auto& v : r["vehicles"])
    for (const char* k :
         {"id", "delivery_ratio", "measurements_taken", "delivered_live", "delivered_total"})
      EXPECT_TRUE(v.contains(k)) << k;
  ASSERT_EQ(r["emitters"].size(), 1u);
  for (const char* k : {"id", "final_error_m", "rms_error_m", "final_nees"})
    EXPECT_TRUE(r["emitters"][0].contains(k)) << k;

  // sim + (fusion, linkmon, record) on the ground + (gateway, ingest, planner, linkmon) per
  // aircraft + the two Discovery Servers (ground and aircraft 1: the mesh's default discovery).
  EXPECT_EQ(r["services"].value("processes", 0), 1 + 3 + 4 * 2 + 2);
  EXPECT_EQ(r["services"].value("restarts", -1), 0);

  // Nothing lost: every measurement taken is held by fusion once backfill has run.
  const uint64_t produced = r["measurements"].value("produced", uint64_t{0});
  EXPECT_GT(produced, 100u) << "the aircraft never reached the emitter";
  // Honest accounting: produced = fused + rejected (with a reason) + lost, per aircraft and in
  // total; lost is signed and never clamped.
  const auto& meas = r["measurements"];
  EXPECT_EQ(meas.value("lost", int64_t{1}), 0);
  EXPECT_EQ(meas.value("fused", uint64_t{0}) + meas.value("rejected", uint64_t{0}), produced);
  EXPECT_EQ(meas.value("held", uint64_t{0}), produced) << "each measurement held exactly once";
  EXPECT_GT(meas.value("fused", uint64_t{0}), produced / 2);
  for (const auto& v : r["vehicles"]) {
    const auto& rej = v["rejected"];
    EXPECT_EQ(v.value("produced", uint64_t{0}),
              v.value("fused", uint64_t{0}) + rej.value("no_pose", uint64_t{0}) +
                  rej.value("invalid", uint64_t{0}) + rej.value("lost_at_source", uint64_t{0}))
        << "aircraft " << v.value("id", 0);
    EXPECT_EQ(v.value("lost", int64_t{1}), 0) << "aircraft " << v.value("id", 0);
    EXPECT_EQ(v.value("journalled", uint64_t{0}), v.value("produced", uint64_t{1}))
        << "aircraft " << v.value("id", 0);
  }
  // The mesh was lossy: some arrived only late (backfill), so the no-loss result is earned.
  uint64_t late = 0, relayed = 0;
  for (const auto& v : r["vehicles"]) {
    late += v.value("delivered_late", uint64_t{0});
    relayed += v.value("delivered_live_beyond_direct_range", uint64_t{0});
  }
  EXPECT_GT(late, 0u);
  // Relay (ch. 6.2.3): measurements arrived live while their aircraft's own direct link to the
  // base was below 5%: the route through the other aircraft carried them.
  EXPECT_GT(relayed, 0u) << "no measurement arrived beyond direct range";
  // Hop by hop: some aircraft's route to the base went through the other one (2 hops), packets
  // crossed that route, and every link's measured delivery is near its truth beta.
  int max_hops = 0;
  for (const auto& v : r["vehicles"]) {
    ASSERT_TRUE(v.contains("relay_hops") && v.contains("route_delivery")) << v.dump();
    max_hops = std::max(max_hops, v.value("relay_hops_max", 0));
  }
  EXPECT_EQ(max_hops, 2);
  EXPECT_EQ(r["mesh_routing"].value("forwarding", ""), "hop-by-hop");
  uint64_t relayed_packets = 0;
  for (const auto& rt : r["routes"])
    if (rt.value("hops", 0) == 2) relayed_packets += rt.value("packets_received", uint64_t{0});
  EXPECT_GT(relayed_packets, 0u) << r["routes"].dump();
  ASSERT_FALSE(r["links"].empty());
  for (const auto& l : r["links"]) {
    if (l.value("packets", uint64_t{0}) < 2000) continue;
    // Binomial spread of a few thousand packets is below 0.03; truth moves within an update.
    EXPECT_NEAR(l["measured_delivery"].get<double>(), l["expected_delivery"].get<double>(), 0.08)
        << l.dump();
  }

  // The estimate converged: a 1250 m-away emitter located to within 60 m by the end, and well
  // within the 800 m listening radius it started from.
  const json& e = r["emitters"][0];
  EXPECT_GE(e.value("final_error_m", -1.0), 0.0);
  EXPECT_LT(e.value("final_error_m", 1e9), 60.0);
  // One run's NEES is a single draw, and the batch covariance leaves out the pose and timing
  // error of a 10x mission (measured 0.5-15 over 13 runs): only gross overconfidence fails here.
  // Filter consistency proper is the 50-run ANEES of `meshsense-lab filters` (docs/estimation.md).
  EXPECT_LT(e.value("final_nees", 1e9), 50.0) << "the covariance is grossly overconfident";

  for (const char* p : {"mission.png", "errors.png", "links.png"})
    EXPECT_TRUE(IsPng(out + "/" + p)) << p;
  for (const char* l : {"sim", "ground-fusion", "ground-linkmon", "aircraft-1-gateway",
                        "aircraft-1-ingest", "aircraft-1-planner", "aircraft-2-linkmon"})
    EXPECT_TRUE(fs::exists(out + "/logs/" + l + ".log")) << l;
  // No namespace of the run is left behind.
  Process ns({Ip(), "netns", "list"});
  ns.Wait(10);
  EXPECT_EQ(ns.Stdout().find("ms" + std::to_string(m.pid())), std::string::npos) << ns.Stdout();
}

// The epoch protocol under loss (issue 11 part 2): three planners (and every other service) run
// over the emulated mesh with 50% and with 90% loss on every link, and the share of epochs each
// lower-priority aircraft planned with the true plans of the aircraft before it (not
// extrapolations) is reported. The loss is the scenario's link model made flat: erfc with its
// centre at 1 m and a width of 100 km is 0.5 erfc(~0) = 0.5 at any distance of the mission, minus
// the offset.
struct Outcome {
  json report;
  double share_true = -1;  ///< aircraft 2 and 3: epochs planned with every higher-priority plan
  int plans = 0;
};

Outcome RunAtLoss(const std::string& dir, double loss) {
  const std::string scenario = dir + "/scenario.yaml";
  std::ofstream(scenario)
      << "name: epoch-loss\n"
      << "duration_s: 100\nseed: 1\n"
      << "base: {x_m: 0, y_m: 0, z_m: 2}\n"
      << "link: {model: erfc, center_m: 1, width_m: 100000, offset: " << 0.5 - (1.0 - loss) << "}\n"
      << "emitters:\n  - {id: 1, x_m: 300, y_m: 200}\n"
      << "aircraft:\n"
      << "  - {id: 1, x_m: 0, y_m: 0, psi_deg: 30, altitude_m: 100, priority: 1}\n"
      << "  - {id: 2, x_m: -50, y_m: 30, psi_deg: 30, altitude_m: 110, "
         "autopilot: udp, priority: 2}\n"
      << "  - {id: 3, x_m: 50, y_m: -30, psi_deg: 30, altitude_m: 120, "
         "priority: 3}\n"
      << "mission: {comm: multihop, order: given, drain_max_wall_s: 30}\n"
      << "planner:\n  search:\n    - {emitter_id: 1, x_m: 250, y_m: 150, "
         "sigma_m: 300}\n";
  const std::string out = dir + "/out";
  // At 2x, not 10x: at 10x a priority slot (0.8 s) is 80 ms of wall time, and how busy the machine
  // was decided the share (10.8% at 90% loss with builds beside the suite, 33.7% idle); at 2x the
  // protocol is what is measured (34.9% idle, 36.8% with two CPU-bound processes beside it).
  Process m({BinDir() + "/meshsense-mission", "run", scenario, "--out", out, "--speed", "2",
             "--mesh", "netns", "--seed", "1"});
  Outcome o;
  const auto rc = m.Wait(240);
  EXPECT_TRUE(rc.has_value()) << "mission still running after 240 s\n" << m.Stderr();
  if (!rc) return o;
  EXPECT_EQ(*rc, 0) << m.Stderr();
  std::ifstream in(out + "/report.json");
  o.report = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!o.report.is_object()) return o;
  int held = 0;
  for (const auto& v : o.report["vehicles"]) {
    // Over the flight (the drain after it has perfect links).
    const json& f = v.value("plans_in_flight", json::object());
    const int plans = f.value("plans", 0), extrapolated = f.value("extrapolated", 0);
    if (v.value("id", 0) == 1) {
      EXPECT_EQ(extrapolated, 0) << "the first aircraft has nobody's plan to wait for";
      continue;
    }
    o.plans += plans;
    held += plans - extrapolated;
  }
  if (o.plans > 0) o.share_true = static_cast<double>(held) / o.plans;
  return o;
}

TEST(MissionEpochProtocol, ShareOfEpochsWithTheTruePlansAtFiftyAndNinetyPercentLinkLoss) {
  if (!CanUseNamespaces()) GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  const std::string base = MakeTempDir("epoch-loss");
  for (const double loss : {0.5, 0.9}) {
    SCOPED_TRACE("loss " + std::to_string(loss));
    const std::string dir = base + "/loss-" + std::to_string(static_cast<int>(loss * 100));
    fs::create_directories(dir);
    const Outcome o = RunAtLoss(dir, loss);
    ASSERT_TRUE(o.report.is_object());
    // The mesh did what it was told: every link that carried traffic lost about `loss`.
    uint64_t packets = 0, delivered = 0;
    for (const auto& l : o.report["links"]) {
      packets += l.value("packets", uint64_t{0});
      delivered += l.value("delivered", uint64_t{0});
    }
    ASSERT_GT(packets, 1000u);
    EXPECT_NEAR(static_cast<double>(delivered) / static_cast<double>(packets), 1.0 - loss, 0.03);
    // 100 s of 5 s epochs: about 20 plans per aircraft.
    EXPECT_GE(o.plans, 2 * 15);
    std::printf(
        "epoch protocol at %.0f%% link loss: %.1f%% of %d epochs (aircraft 2, 3) planned "
        "with the true higher-priority plans\n",
        loss * 100, o.share_true * 100, o.plans);
    RecordProperty("share_true_plans_loss_" + std::to_string(static_cast<int>(loss * 100)),
                   std::to_string(o.share_true));
    // Issue 11's targets: >= 90% at 50% loss and >= 50% at 90%. Measured with plans written
    // once: 26% and 5%; repeated every 0.1 s of clock time: 98.9% and 34.9-36.8%; every 0.05 s
    // (the default): 100% and 70.4% (docs/planner.md). Both targets are held.
    EXPECT_GE(o.share_true, loss < 0.7 ? 0.9 : 0.5);
  }
}

}  // namespace
}  // namespace meshsense::testing
