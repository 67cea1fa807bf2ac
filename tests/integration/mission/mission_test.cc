// A two-aircraft mission at 10x over the emulated mesh (network namespaces): the far emitter of
// ch. 6.2 is localised, the far aircraft's measurements reach the base through the other one
// while its own link is gone, nothing is lost once backfill has run, and the report and pictures
// are complete.
#include <unistd.h>

#include <cmath>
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

  // Every key of CONTRACTS.md.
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

  // sim + (fusion, linkmon) on the ground + (gateway, ingest, planner, linkmon) per aircraft.
  EXPECT_EQ(r["services"].value("processes", 0), 1 + 2 + 4 * 2);
  EXPECT_EQ(r["services"].value("restarts", -1), 0);

  // Nothing lost: every measurement taken is held by fusion once backfill has run.
  const uint64_t produced = r["measurements"].value("produced", uint64_t{0});
  EXPECT_GT(produced, 100u) << "the aircraft never reached the emitter";
  EXPECT_EQ(r["measurements"].value("lost", uint64_t{1}), 0u);
  EXPECT_EQ(r["measurements"].value("fused", uint64_t{0}), produced);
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

}  // namespace
}  // namespace meshsense::testing
