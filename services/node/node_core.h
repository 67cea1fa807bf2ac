#pragma once
// meshsense-node's plan (docs/containers.md, "One container per node"): which of the node's
// services to run, from its configuration file, and the command line of each. Pure: no process is
// started here (services/node/node_main.cc supervises them with common/process).

#include <string>
#include <vector>

#include "common/process/supervisor.h"
#include "common/util/config.h"

namespace meshsense::node {

/// The services meshsense-node can run, in the order it starts them: the discovery server before
/// the services that discover through it, the autopilot gateway before what reads its poses.
const std::vector<std::string>& RunnableServices();

struct NodeOptions {
  std::string config_path;  ///< the node's configuration file, passed to every service
  int node_id = -1;         ///< passed as --node-id when >= 0 (otherwise the file's node_id)
  std::string bin_dir;      ///< where meshsense-<service> is; empty: found in PATH
  /// Services named on the command line; empty: the configuration's `node.services`, or else
  /// every runnable service that has a section in the file.
  std::vector<std::string> services;
};

struct NodePlan {
  std::vector<std::string> services;            ///< in start order
  std::vector<process::ProcessSpec> processes;  ///< one per service, restarted on exit
  double stop_grace_s = 5.0;  ///< SIGTERM, then SIGKILL after this (node.stop_grace_s)
};

/// The plan for `config` (the node's file, already loaded). Validates the `node:` section only
/// (each service validates its own): throws ConfigError for a key of it that is not a setting, an
/// unknown or repeated service, or when nothing would run.
NodePlan PlanNode(const Config& config, const NodeOptions& options);

}  // namespace meshsense::node
