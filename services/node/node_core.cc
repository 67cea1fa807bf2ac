#include "node_core.h"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace meshsense::node {

const std::vector<std::string>& RunnableServices() {
  static const std::vector<std::string> kServices = {"discovery", "gateway", "ingest", "fusion",
                                                     "planner",   "linkmon", "record", "console"};
  return kServices;
}

namespace {

std::string Known() {
  std::string s;
  for (const auto& n : RunnableServices()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

NodePlan PlanNode(const Config& config, const NodeOptions& options) {
  const Config section = config.Section("node");
  NodePlan plan;
  plan.stop_grace_s = section.GetInRange<double>("stop_grace_s", 5.0, 0.1, 60.0);
  std::vector<std::string> wanted = options.services;
  const char* from = "--services";
  if (wanted.empty()) {
    wanted = section.GetList<std::string>("services", {});
    from = "node.services";
  } else {
    section.Skip("services");
  }
  if (wanted.empty()) {
    from = "";
    for (const auto& s : RunnableServices())
      if (config.Has(s)) wanted.push_back(s);
    if (wanted.empty())
      config.Fail("node.services",
                  "no service to run: name them (" + Known() + ") or give them sections");
  }
  // A name given on the command line is a usage error there, not a key of the file.
  const bool cli = !options.services.empty();
  const auto fail = [&](const std::string& what) {
    if (cli) throw std::invalid_argument("--services: " + what);
    config.Fail("node.services", what);
  };
  std::set<std::string> seen;
  for (const auto& s : wanted) {
    const auto& known = RunnableServices();
    if (std::find(known.begin(), known.end(), s) == known.end())
      fail("'" + s + "'" + (*from && !cli ? std::string(" (") + from + ")" : "") +
           " is not a service meshsense-node runs (" + Known() + ")");
    if (!seen.insert(s).second) fail("'" + s + "' is named twice");
  }
  // The rest of the file is the services' to validate; a misspelt key of `node:` fails here.
  for (const auto& key : config.Keys())
    if (key != "node") config.Skip(key);
  config.Finish();
  // Start order is RunnableServices()'s, whatever order they were named in.
  for (const auto& s : RunnableServices())
    if (seen.count(s)) plan.services.push_back(s);
  for (const auto& s : plan.services) {
    process::ProcessSpec p;
    p.name = s;
    p.argv = {(options.bin_dir.empty() ? "" : options.bin_dir + "/") + "meshsense-" + s};
    if (!options.config_path.empty())
      p.argv.insert(p.argv.end(), {"--config", options.config_path});
    if (options.node_id >= 0)
      p.argv.insert(p.argv.end(), {"--node-id", std::to_string(options.node_id)});
    p.restart = true;
    plan.processes.push_back(std::move(p));
  }
  return plan;
}

}  // namespace meshsense::node
