#pragma once
// meshsense-mission: the main job. `run` starts the simulator and every service of every node as
// its own process (each node in its own network namespace with the emulated mesh, or all on
// loopback with --mesh ideal), supervises them, shows progress, stops everything and writes the
// report; `soak` does the same for a long time with faults injected on a seeded schedule.

#include <cstdint>
#include <string>
#include <vector>

namespace meshsense::mission {

struct MissionFlags {
  std::string scenario;
  std::string out;
  double speed = 10.0;
  std::string mesh = "netns";  ///< netns | ideal
  uint64_t seed = 1;
  bool seed_given = false;
  // soak
  bool soak = false;
  double duration_s = 0;              ///< sim seconds (soak: required; run: the scenario's)
  std::vector<std::string> faults;    ///< kill, partition, disconnect, discovery
  std::string discovery;              ///< server | peers | "" (the scenario's mission.discovery)
  std::string security = "scenario";  ///< on | off | scenario (the scenario's mission.security)
  bool keep_namespaces = false;
  /// --console [ADDR]: run meshsense-console on the ground node, reachable at ADDR on this
  /// machine ("": no console).
  std::string console;
  /// meshsense-record on the ground node writes every topic to <out>/mission.mcap (run only).
  bool record = false;
  /// --containers IMAGE: every process in a podman container of its own (docs/containers.md);
  /// empty: plain processes in the nodes' namespaces.
  std::string containers;
};

/// Runs a mission; returns the process exit code. Errors before the mission starts throw.
int RunMission(const MissionFlags& flags);

}  // namespace meshsense::mission
