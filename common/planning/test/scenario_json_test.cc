#include "common/planning/scenario_json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "common/planning/utility.h"

namespace meshsense::planning {
namespace {

using nlohmann::json;

json Document() {
  return json::parse(R"({
    "comm": "multihop", "base": [0, 0, 2], "dt": 1,
    "link": {"center": 461, "width": 195, "offset": 0.085}, "sigma_db": 2.9,
    "Q": [1e-2, 1e-2, 5e-10, 5e-9],
    "vehicles": [
      {"x": 300, "y": 0, "z": 100, "psi": 0.3, "v0": 18, "omega_max": 0.314159,
       "turn_rates": [0.1, 0.2, -0.3, 0.0, 0.31]},
      {"x": 650, "y": 120, "z": 120, "psi": -1.2, "v0": 14, "omega_max": 0.404916,
       "turn_rates": [0.4, 0.4, 0.4, -0.1, 0.0]}],
    "targets": [
      {"mean": [800, 200, 11.5, 3.5], "cov": [2e4,0,0,0, 0,2e4,0,0, 0,0,1e-7,0, 0,0,0,2e-4]},
      {"mean": [-100, 400, 11.0, 3.4], "cov": [1e4,500,0,0, 500,3e4,0,0, 0,0,1e-7,0, 0,0,0,2e-4]}]
  })");
}

Scenario Equivalent() {
  Scenario s;
  s.comm = Comm::kMultihop;
  s.steps = 5;
  s.vehicles = {VehicleState{300, 0, 100, 0.3, 18, 0.314159},
                VehicleState{650, 120, 120, -1.2, 14, 0.404916}};
  TargetPrior a, b;
  a.mean = Vec4(800, 200, 11.5, 3.5);
  a.cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  b.mean = Vec4(-100, 400, 11.0, 3.4);
  b.cov = Vec4(1e4, 3e4, 1e-7, 2e-4).asDiagonal();
  b.cov(0, 1) = b.cov(1, 0) = 500;
  s.targets = {a, b};
  return s;
}

const Plan kPlan = {{0.1, 0.2, -0.3, 0.0, 0.31}, {0.4, 0.4, 0.4, -0.1, 0.0}};

TEST(EvalUtilityJson, AgreesWithTheLibrary) {
  const json out = EvalUtilityJson(Document());
  UtilityDetails d;
  const double j = EvaluatePlan(Equivalent(), kPlan, &d);
  EXPECT_NEAR(out["utility"].get<double>(), j, 1e-12 * j);
  ASSERT_EQ(out["per_target"].size(), 2u);
  EXPECT_NEAR(out["per_target"][1].get<double>(), d.per_target[1], 1e-12 * j);
  ASSERT_EQ(out["beta"].size(), 2u);
  ASSERT_EQ(out["beta"][1].size(), 5u);
  for (int n = 0; n < 2; ++n)
    for (int t = 0; t < 5; ++t) EXPECT_EQ(out["beta"][n][t].get<double>(), d.beta[n][t]);
}

TEST(EvalUtilityJson, BadInputsAreErrors) {
  auto rejects = [](const json& doc, const std::string& needle) {
    try {
      EvalUtilityJson(doc);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "accepted: " << needle;
  };
  json d = Document();
  d["vehicles"] = json::array();
  rejects(d, "no vehicles");
  d = Document();
  d["vehicles"][0]["x"] = nullptr;  // JSON has no NaN: null or a string is the closest
  rejects(d, "vehicles[0].x");
  d = Document();
  d["targets"][0]["cov"][0] = -5;
  rejects(d, "positive definite");
  d = Document();
  d["targets"][0]["cov"][1] = 7;  // not symmetric
  rejects(d, "symmetric");
  d = Document();
  d["targets"][0]["mean"] = {1, 2, 3};
  rejects(d, "4 numbers");
  d = Document();
  d["vehicles"][1]["turn_rates"] = {0.1};
  rejects(d, "same number");
  d = Document();
  d["vehicles"][0]["turn_rates"][0] = 2.0;
  rejects(d, "omega_max");
  d = Document();
  d["comm"] = "carrier-pigeon";
  rejects(d, "comm");
  rejects(json::array(), "object");
  rejects(json::parse(R"({"vehicles": [{"turn_rates": [0]}], "targets": []})"), "no targets");
}

TEST(EvalUtilityJson, TheLabBinaryAgrees) {
  const char* bin = std::getenv("MESHSENSE_BIN_DIR");
  const std::string lab = bin ? std::string(bin) + "/meshsense-lab" : "";
  if (lab.empty() || !std::ifstream(lab).good()) GTEST_SKIP() << "meshsense-lab not built";
  const std::string in = testing::TempDir() + "eval_utility_in.json";
  const std::string out = testing::TempDir() + "eval_utility_out.json";
  std::ofstream(in) << Document().dump();
  ASSERT_EQ(std::system((lab + " eval-utility --input " + in + " --json > " + out).c_str()), 0);
  json got;
  std::ifstream(out) >> got;
  const double j = EvaluatePlan(Equivalent(), kPlan);
  EXPECT_NEAR(got["utility"].get<double>(), j, 1e-12 * j);
  // A bad document: non-zero exit, no crash.
  std::ofstream(in) << R"({"vehicles": [], "targets": []})";
  EXPECT_NE(
      std::system((lab + " eval-utility --input " + in + " --json > " + out + " 2>&1").c_str()), 0);
  std::remove(in.c_str());
  std::remove(out.c_str());
}

}  // namespace
}  // namespace meshsense::planning
