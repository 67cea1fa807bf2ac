// meshsense-lab mission-loop flies what the live mission flies with the same scenario file: its
// network (mission.comm) and its priority order (mission.order), unless --order says otherwise.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

struct LabRun {
  int rc = -1;
  nlohmann::json out;
  std::string err;
};

LabRun MissionLoop(const std::string& scenario, const std::vector<std::string>& extra = {},
                   const std::string& duration_s = "20") {
  std::vector<std::string> argv = {BinDir() + "/meshsense-lab",
                                   "mission-loop",
                                   scenario,
                                   "--runs",
                                   "1",
                                   "--seed",
                                   "1",
                                   "--duration",
                                   duration_s,
                                   "--json"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Process p(argv);
  LabRun r;
  r.rc = p.Wait(120).value_or(-1);
  r.err = p.Stderr();
  if (r.rc == 0) r.out = nlohmann::json::parse(p.Stdout());
  return r;
}

std::string Scenario(const std::string& name) {
  return SourceDir() + "/deploy/scenarios/" + name + ".yaml";
}

TEST(LabMissionLoop, FliesTheScenariosNetworkAndOrder) {
  // 300 s: long enough for the aircraft to reach the emitter, 1250 m out, and measure it.
  const LabRun direct = MissionLoop(Scenario("two-uav-far-direct"), {}, "300");
  ASSERT_EQ(direct.rc, 0) << direct.err;
  EXPECT_EQ(direct.out["comm"], "direct");
  EXPECT_EQ(direct.out["order"], "given");
  const LabRun multihop = MissionLoop(Scenario("two-uav-far-multihop"), {}, "300");
  ASSERT_EQ(multihop.rc, 0) << multihop.err;
  EXPECT_EQ(multihop.out["comm"], "multihop");
  // The same aircraft and emitter, beyond the base's direct range: a relay delivers more.
  EXPECT_LT(direct.out["per_run"][0]["delivered_mi"].get<double>(),
            multihop.out["per_run"][0]["delivered_mi"].get<double>());
}

TEST(LabMissionLoop, OrderFlagOverridesTheScenario) {
  const LabRun r = MissionLoop(Scenario("default"), {"--order", "auto"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out["order"], "auto");
  EXPECT_EQ(r.out["comm"], "multihop");
}

TEST(LabMissionLoop, ABadMissionSectionIsAClearError) {
  const std::string dir = MakeTempDir("lab-mission");
  std::ifstream in(Scenario("single-near"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("mission:");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + std::string("mission:").size(), "\n  comm: carrier-pigeon");
  const std::string bad = dir + "/bad.yaml";
  std::ofstream(bad) << text;
  const LabRun r = MissionLoop(bad);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("comm"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace meshsense::testing
