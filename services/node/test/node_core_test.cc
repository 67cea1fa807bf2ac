#include "services/node/node_core.h"

#include <gtest/gtest.h>

namespace meshsense::node {
namespace {

NodePlan Plan(const std::string& yaml, NodeOptions o = {}) {
  return PlanNode(Config::FromString(yaml, "node.yaml"), o);
}

std::string ErrorOf(const std::string& yaml, NodeOptions o = {}) {
  try {
    Plan(yaml, o);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::invalid_argument& e) {  // --services
    return std::string("usage: ") + e.what();
  }
  return "";
}

TEST(NodeCore, TheSectionsInTheFileSayWhichServicesRunInStartOrder) {
  // An aircraft's file as deploy/containers/config writes it, sections in another order.
  const NodePlan p = Plan(
      "node_id: 2\nlinkmon: {vehicle_id: 2}\nplanner: {vehicle_id: 2}\n"
      "ingest: {vehicle_id: 2}\ngateway: {vehicle_id: 2}\ndds: {domain_id: 10}\n");
  EXPECT_EQ(p.services, (std::vector<std::string>{"gateway", "ingest", "planner", "linkmon"}));
  EXPECT_DOUBLE_EQ(p.stop_grace_s, 5.0);
}

TEST(NodeCore, EveryServiceGetsTheFileTheNodeIdAndItsProgram) {
  NodeOptions o;
  o.config_path = "/etc/meshsense/node-0.yaml";
  o.node_id = 0;
  o.bin_dir = "/usr/local/bin";
  const NodePlan p = Plan("fusion: {}\nlinkmon: {position: [0, 0, 2]}\n", o);
  ASSERT_EQ(p.processes.size(), 2u);
  EXPECT_EQ(p.processes[0].name, "fusion");
  EXPECT_EQ(p.processes[0].argv,
            (std::vector<std::string>{"/usr/local/bin/meshsense-fusion", "--config",
                                      "/etc/meshsense/node-0.yaml", "--node-id", "0"}));
  EXPECT_TRUE(p.processes[0].restart);
  EXPECT_EQ(p.processes[1].argv[0], "/usr/local/bin/meshsense-linkmon");
}

TEST(NodeCore, WithoutABinDirectoryAndNodeIdTheProgramIsFoundInPathAndTheFileNamesTheNode) {
  const NodePlan p = Plan("planner: {}\n");
  ASSERT_EQ(p.processes.size(), 1u);
  EXPECT_EQ(p.processes[0].argv, (std::vector<std::string>{"meshsense-planner"}));
}

TEST(NodeCore, NodeServicesAndTheCommandLineChooseOverTheSections) {
  const std::string yaml =
      "node: {services: [linkmon, planner], stop_grace_s: 2}\nplanner: {}\nlinkmon: {}\n"
      "ingest: {}\n";
  NodePlan p = Plan(yaml);
  EXPECT_EQ(p.services, (std::vector<std::string>{"planner", "linkmon"}));
  EXPECT_DOUBLE_EQ(p.stop_grace_s, 2.0);
  NodeOptions o;
  o.services = {"ingest"};
  p = Plan(yaml, o);
  EXPECT_EQ(p.services, (std::vector<std::string>{"ingest"}));
}

TEST(NodeCore, ABadNodeSectionFailsInOneLineNamingTheKey) {
  EXPECT_NE(
      ErrorOf("node: {services: [planer]}\n").find("'planer' (node.services) is not a service"),
      std::string::npos);
  EXPECT_NE(ErrorOf("node: {services: [planner, planner]}\n").find("named twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf("node: {servics: [planner]}\nplanner: {}\n").find("node.servics"),
            std::string::npos);
  EXPECT_NE(ErrorOf("node: {stop_grace_s: 0}\nplanner: {}\n").find("node.stop_grace_s"),
            std::string::npos);
  // Nothing to run: neither named nor with a section (the simulator is not a node's service).
  EXPECT_NE(ErrorOf("node_id: 1\nsim: {}\n").find("no service to run"), std::string::npos);
  NodeOptions o;
  o.services = {"sim"};
  EXPECT_NE(ErrorOf("planner: {}\n", o).find("usage: --services: 'sim' is not a service"),
            std::string::npos);
  o.services = {"planner", "planner"};
  EXPECT_NE(ErrorOf("planner: {}\n", o).find("usage: --services: 'planner' is named twice"),
            std::string::npos);
}

TEST(NodeCore, TheServicesSectionsAreLeftToTheServicesToValidate) {
  // Keys meshsense-node does not know outside `node:` are not its to reject.
  EXPECT_EQ(ErrorOf("planner: {not_a_planner_key: 1}\nwhatever: 2\n"), "");
}

}  // namespace
}  // namespace meshsense::node
