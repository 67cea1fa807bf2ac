#pragma once
// The launcher's internals, shared by its parts (docs/mission.md): mission.cc (start-up, the
// flight, the drain), mission_configs.cc (every process's configuration file), mission_mesh.cc
// (the emulated mesh's drops and routes), mission_faults.cc (the soak's faults and their
// recovery) and mission_report.cc (report.json, soak.json, the pictures).

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include "common/dds/participant.h"
#include "common/io/journal.h"
#include "common/mesh/routing.h"
#include "common/netns/command.h"
#include "common/netns/forward.h"
#include "common/netns/mesh.h"
#include "common/process/notify_listener.h"
#include "common/process/supervisor.h"
#include "common/util/clock.h"
#include "containers.h"
#include "ground_watch.h"
#include "mission.h"
#include "observer.h"
#include "report.h"
#include "services/console/console_core.h"
#include "services/sim/scenario.h"

namespace meshsense::mission {

namespace fs = std::filesystem;
using json = nlohmann::json;
using process::MonotonicS;
using process::ProcessSpec;
using process::Supervisor;

constexpr uint32_t kSimNodeId = 999;      // the simulator's node id (and PKI grant)
constexpr uint32_t kMonitorNodeId = 998;  // the launcher's observer

/// `name` in the directory of this program (every meshsense program is installed beside it).
std::string Bin(const std::string& name);

/// The scenario's `mission:` section.
struct Settings {
  std::string comm = "multihop";
  std::string order = "given";
  bool security = false;
  double drain_max_wall_s = 120;
  double drain_margin_sim_s = 60;
  double startup_timeout_s = 60;
  double planner_budget_s = 0.5;
  int planner_evaluations = 5000;
  double mesh_update_s = 1.0;
  double route_hysteresis = 0.1;
  double hop_penalty = 0.0;
  std::string log_level = "info";
  bool fusion_search_prior = true;  ///< planner.search is fusion's prior too
  /// With the emulated mesh: `server` (a Discovery Server on the ground station, a backup on an
  /// aircraft, every participant a client of both; the default, docs/deployment.md "Discovery
  /// Server") or `peers` (unicast initial peers, the fallback).
  std::string discovery = "server";
  uint32_t discovery_backup = 0;  ///< the aircraft running the backup server (0: first in order)
  /// The flight starts when every planner has matched every planner's plan writer, or after this.
  double discovery_wait_s = 60;
  double discovery_server_lease_s = 5;  ///< the servers' lease (0: the profile's 300 s)

  static Settings From(const Config& c) {
    Settings s;
    s.comm = c.GetChoice("comm", s.comm, {"perfect", "direct", "multihop"});
    s.order = c.GetChoice("order", s.order, {"given", "auto"});
    s.security = c.Get<bool>("security", s.security);
    s.drain_max_wall_s = c.GetInRange<double>("drain_max_wall_s", s.drain_max_wall_s, 0.0, 3600.0);
    s.drain_margin_sim_s =
        c.GetInRange<double>("drain_margin_sim_s", s.drain_margin_sim_s, 1.0, 36000.0);
    s.startup_timeout_s =
        c.GetInRange<double>("startup_timeout_s", s.startup_timeout_s, 1.0, 600.0);
    s.planner_budget_s = c.GetInRange<double>("planner_budget_s", s.planner_budget_s, 0.001, 60.0);
    s.planner_evaluations =
        c.GetInRange<int>("planner_evaluations", s.planner_evaluations, 10, 10000000);
    s.mesh_update_s = c.GetInRange<double>("mesh_update_s", s.mesh_update_s, 0.1, 60.0);
    s.route_hysteresis = c.GetInRange<double>("route_hysteresis", s.route_hysteresis, 0.0, 0.99);
    s.hop_penalty = c.GetInRange<double>("hop_penalty", s.hop_penalty, 0.0, 0.99);
    s.log_level =
        c.GetChoice("log_level", s.log_level, {"trace", "debug", "info", "warn", "error"});
    s.fusion_search_prior = c.Get<bool>("fusion_search_prior", s.fusion_search_prior);
    s.discovery = c.GetChoice("discovery", s.discovery, {"server", "peers"});
    s.discovery_backup = c.GetInRange<uint32_t>("discovery_backup", 0, 0, 254);
    s.discovery_wait_s = c.GetInRange<double>("discovery_wait_s", s.discovery_wait_s, 0.0, 600.0);
    s.discovery_server_lease_s =
        c.GetInRange<double>("discovery_server_lease_s", s.discovery_server_lease_s, 0.0, 3600.0);
    return s;
  }
};

struct NodeInfo {
  uint32_t id = 0;
  std::string ip = "127.0.0.1";
  std::string config;
};

class Mission {
 public:
  explicit Mission(const MissionFlags& f) : f_(f) {}
  int Run();

 private:
  void Prepare();
  void MakeConfigs();
  void Overrides(YAML::Node* n, std::initializer_list<const char*> sections) const;
  YAML::Node CommonConfig(uint32_t node_id, const std::string& ip) const;
  void StartServers();
  void WaitForTeam();
  void StartSim();
  void StartNodes();
  void Start(const std::string& name, std::vector<std::string> argv, uint32_t node_id,
             bool wait_ready);
  std::vector<std::string> Prefix(uint32_t node) const;
  void UpdateMesh(bool perfect);
  void Progress(bool final_line);
  bool Drained() const;
  void WriteReport(const std::string& outcome);
  void InjectFault(std::mt19937_64& rng);
  void EndPartitionIfDue();
  void PrepareConsole();
  void StartConsole();
  void EndPartition();
  void WatchRecovery(size_t entry, uint32_t node, const std::string& service, bool server = false);
  void CheckRecoveries();

  MissionFlags f_;
  Settings settings_;
  sim::Scenario scenario_;
  std::string out_, run_, logs_, cfg_dir_, pki_;
  uint32_t domain_ = 0;
  std::unique_ptr<netns::Mesh> mesh_;
  std::unique_ptr<mesh::MeshRouter> router_;
  std::map<uint32_t, NodeInfo> nodes_;  // 0 = ground, aircraft ids
  NodeInfo sim_node_;
  std::unique_ptr<Supervisor> sup_;
  std::unique_ptr<Containers> containers_;  // --containers: every process in its own container
  // Each service process's node and service ("aircraft-2-planner" -> 2, "planner").
  std::map<std::string, std::pair<uint32_t, std::string>> services_;
  std::map<std::string, std::unique_ptr<NotifyListener>> notify_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<Observer> obs_;
  std::unique_ptr<GroundWatch> ground_;  // the emulated mesh: what the ground station hears
  std::optional<console::ListenAddress> console_;  // where the browser connects (--console)
  std::unique_ptr<netns::TcpForward> console_forward_;
  json endpoints_;
  int64_t start_ns_ = 0;
  double duration_s_ = 0;
  std::vector<json> drops_log_;
  std::vector<json> counters_log_;
  // soak
  int faults_injected_ = 0;
  int kills_ = 0;
  std::vector<json> fault_log_;
  uint32_t partitioned_ = 0;
  bool disconnected_ = false;  // the partition is a network disconnect (interface down)
  int64_t partition_end_ns_ = 0;
  // Faults whose recovery is awaited: a killed service's next instance reporting health, or a
  // cut-off aircraft's measurements reaching fusion again after its links are back.
  struct Pending {
    size_t entry;
    uint32_t node;
    std::string service;
    uint64_t baseline;
    int64_t since_ns;
    bool server = false;  ///< a Discovery Server: recovered once it knows every live participant
  };
  std::vector<Pending> pending_;
  /// Killed services the ground watch has not heard again yet (`heard_at_ground_s`).
  struct GroundPending {
    size_t entry;
    uint32_t node;
    std::string service;
    uint32_t baseline;
    int64_t since_ns;
  };
  std::vector<GroundPending> ground_pending_;
  /// Discovery Servers (settings_.discovery == "server" on the emulated mesh): node of the
  /// primary (the ground station, 0) and of the backup; the launcher's names for them.
  bool servers_ = false;
  uint32_t backup_node_ = 0;
  std::string primary_name_, backup_name_;
  json startup_ = json::object();  ///< report.json `startup`
  int failsafe_before_ = 0;
  double started_wall_ = 0;
};

}  // namespace meshsense::mission
