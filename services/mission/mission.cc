#include "mission.h"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "common/dds/participant.h"
#include "common/io/journal.h"
#include "common/mesh/routing.h"
#include "common/netns/command.h"
#include "common/netns/forward.h"
#include "common/netns/mesh.h"
#include "common/process/supervisor.h"
#include "common/service/notify_listener.h"
#include "common/util/clock.h"
#include "containers.h"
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

namespace {

constexpr uint32_t kSimNodeId = 999;      // the simulator's node id (and PKI grant)
constexpr uint32_t kMonitorNodeId = 998;  // the launcher's observer

std::atomic<bool> g_interrupted{false};

std::string Bin(const std::string& name) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return (self.parent_path() / name).string();
}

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
  /// aircraft, every participant a client of both) or `peers` (unicast initial peers).
  std::string discovery = "peers";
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
  void WatchRecovery(size_t entry, uint32_t node, const std::string& service);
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
  /// Discovery Servers (settings_.discovery == "server" on the emulated mesh): node of the
  /// primary (the ground station, 0) and of the backup; the launcher's names for them.
  bool servers_ = false;
  uint32_t backup_node_ = 0;
  std::string primary_name_, backup_name_;
  json startup_ = json::object();  ///< report.json `startup`
  int failsafe_before_ = 0;
  double started_wall_ = 0;
};

void Mission::Prepare() {
  scenario_ = sim::Scenario::Load(f_.scenario);
  {
    Config c = Config::Load(f_.scenario);
    settings_ = Settings::From(c.Section("mission"));
  }
  if (f_.security == "on") settings_.security = true;
  if (f_.security == "off") settings_.security = false;
  if (!f_.discovery.empty()) settings_.discovery = f_.discovery;
  duration_s_ =
      f_.soak ? f_.duration_s : (f_.duration_s > 0 ? f_.duration_s : scenario_.duration_s);
  out_ = fs::absolute(f_.out).string();
  run_ = out_ + "/run";
  logs_ = out_ + "/logs";
  cfg_dir_ = out_ + "/config";
  for (const auto& d : {out_, run_, logs_, cfg_dir_}) fs::create_directories(d);
  // A fresh run: every segment of every journal (docs/datapath.md, "Journal format").
  fs::remove(run_ + "/go");
  io::Journal::Remove(run_ + "/fusion.journal");
  for (const auto& a : scenario_.aircraft)
    io::Journal::Remove(run_ + "/ingest-" + std::to_string(a.id) + ".journal");
  domain_ = static_cast<uint32_t>(getpid() % 200) + 10;
  sup_ = std::make_unique<Supervisor>(logs_);

  std::vector<uint32_t> ids = {0};
  for (const auto& a : scenario_.aircraft) ids.push_back(a.id);
  if (!f_.containers.empty()) {
    if (f_.mesh != "netns")
      throw ConfigError(
          "--containers needs --mesh netns (each container joins its node's "
          "network namespace)");
    const std::string why = Containers::Unusable(f_.containers);
    if (!why.empty()) throw std::runtime_error("--containers: " + why);
    Containers::RemoveStale();
    containers_ = std::make_unique<Containers>(f_.containers, "ms" + std::to_string(getpid()),
                                               out_ + "/containers.conf");
  }
  PrepareConsole();  // its listening socket in the host's namespace, before the launcher leaves it
  if (f_.mesh == "netns") {
    if (geteuid() != 0)
      throw std::runtime_error("--mesh netns needs root (network namespaces); use --mesh ideal");
    netns::Mesh::RemoveStale();
    const int subnet = static_cast<int>(getpid() % 400) + 50;
    mesh_ = std::make_unique<netns::Mesh>(
        netns::Mesh::Create("ms" + std::to_string(getpid()), ids, /*with_sim=*/true, subnet));
    for (uint32_t id : ids) nodes_[id] = {id, mesh_->node(id).ip, ""};
    sim_node_ = {kSimNodeId, mesh_->node(netns::kSimNode).ip, ""};
    mesh::RouterOptions ro;
    ro.multihop = settings_.comm == "multihop";
    ro.hysteresis = settings_.route_hysteresis;
    ro.hop_penalty = settings_.hop_penalty;
    router_ = std::make_unique<mesh::MeshRouter>(ids, ro);
    // The launcher watches from the simulator's namespace, which the mesh never drops.
    const std::string ns = "/run/netns/" + mesh_->node(netns::kSimNode).ns;
    const int fd = open(ns.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || setns(fd, CLONE_NEWNET) != 0)
      throw std::runtime_error("cannot enter the simulator's namespace " + ns);
    close(fd);
  } else {
    for (uint32_t id : ids) nodes_[id] = {id, "127.0.0.1", ""};
    sim_node_ = {kSimNodeId, "127.0.0.1", ""};
  }
  servers_ = mesh_ && settings_.discovery == "server";
  if (servers_) {
    // The backup on the first aircraft in the priority order unless the scenario names one.
    std::vector<std::pair<uint32_t, uint32_t>> prio;
    for (const auto& a : scenario_.aircraft) prio.emplace_back(a.priority, a.id);
    std::sort(prio.begin(), prio.end());
    backup_node_ = settings_.discovery_backup ? settings_.discovery_backup : prio.front().second;
    if (!nodes_.count(backup_node_) || backup_node_ == 0)
      throw ConfigError(f_.scenario + ": mission.discovery_backup: " +
                        std::to_string(backup_node_) + " is not an aircraft of the scenario");
  }
  if (settings_.security) {
    pki_ = out_ + "/pki";
    fs::remove_all(pki_);
    std::string nodes;
    for (uint32_t id : ids) nodes += std::to_string(id) + " ";
    nodes += std::to_string(kMonitorNodeId);
    const std::string tool =
        fs::path(Bin("meshsense-mission")).parent_path().parent_path().parent_path().string() +
        "/deploy/security/make-pki";
    std::string found =
        fs::exists(tool) ? tool : std::string(MESHSENSE_SOURCE_DIR) + "/deploy/security/make-pki";
    netns::RunChecked({found, "init", pki_, "--nodes", nodes, "--sim"});
  }
  MakeConfigs();
}

YAML::Node Mission::CommonConfig(uint32_t node_id, const std::string& ip) const {
  YAML::Node n;
  n["node_id"] = node_id;
  n["clock"] = "sim";
  n["log_level"] = settings_.log_level;
  // The mission's aircraft: samples naming any other vehicle are rejected (docs/topics.md).
  for (const auto& a : scenario_.aircraft) n["vehicles"].push_back(a.id);
  YAML::Node dds;
  dds["domain_id"] = domain_;
  if (mesh_) {
    // Across namespaces shared memory would bypass the emulated links: UDP only.
    dds["shm"] = false;
    dds["interfaces"].push_back(ip);
    if (servers_) {
      dds["discovery_server"] = nodes_.at(0).ip;
      dds["discovery_server_backup"] = nodes_.at(backup_node_).ip;
    } else {
      for (const auto& [id, n2] : nodes_) dds["peers"].push_back(n2.ip);
      dds["peers"].push_back(sim_node_.ip);
      dds["max_initial_peers"] = 8;
    }
  }
  if (settings_.security) {
    const std::string me = pki_ + "/node-" + std::to_string(node_id);
    dds["security"]["ca"] = pki_ + "/ca.pem";
    dds["security"]["certificate"] = me + "/cert.pem";
    dds["security"]["private_key"] = me + "/key.pem";
    dds["security"]["governance"] = pki_ + "/governance.p7s";
    dds["security"]["permissions"] = me + "/permissions.p7s";
    dds["security"]["crl"] = pki_ + "/crl.pem";
  }
  n["dds"] = dds;
  return n;
}

void Mission::Overrides(YAML::Node* n, std::initializer_list<const char*> sections) const {
  // The scenario's own sections (planner:, fusion:, ...) override what the launcher generates.
  const YAML::Node file = YAML::LoadFile(f_.scenario);
  for (const char* sec : sections) {
    const YAML::Node s = file[sec];
    if (!s) continue;
    if (!s.IsMap())
      throw std::runtime_error(f_.scenario + ": " + sec + ": must be a map of that service's keys");
    for (const auto& kv : s) (*n)[sec][kv.first.as<std::string>()] = YAML::Clone(kv.second);
  }
}

void Mission::MakeConfigs() {
  std::vector<std::pair<uint32_t, uint32_t>> prio;  // (priority, id)
  for (const auto& a : scenario_.aircraft) prio.emplace_back(a.priority, a.id);
  std::sort(prio.begin(), prio.end());
  auto write = [&](const std::string& name, const YAML::Node& n) {
    YAML::Emitter e;
    e << n;
    const std::string path = cfg_dir_ + "/" + name + ".yaml";
    std::ofstream(path) << e.c_str() << "\n";
    return path;
  };
  // Ground station: fusion and its link monitor.
  {
    YAML::Node n = CommonConfig(0, nodes_[0].ip);
    n["fusion"]["journal"] = run_ + "/fusion.journal";
    // Where the team was told to look is the fusion center's prior too (docs/estimation.md
    // "Search areas").
    if (const YAML::Node search = YAML::LoadFile(f_.scenario)["planner"]["search"];
        search && search.IsSequence() && settings_.fusion_search_prior)
      n["fusion"]["search"] = YAML::Clone(search);
    n["linkmon"]["position"].push_back(scenario_.base.x());
    n["linkmon"]["position"].push_back(scenario_.base.y());
    n["linkmon"]["position"].push_back(scenario_.base.z());
    if (console_) {
      // Inside the ground namespace the console listens on that namespace's own loopback; the
      // launcher forwards the requested address of this machine to it (StartConsole).
      YAML::Node c = n["console"];
      c["listen"] = (mesh_ ? std::string("127.0.0.1") : console_->host) + ":" +
                    std::to_string(console_->port);
      for (double v : {scenario_.base.x(), scenario_.base.y(), scenario_.base.z()})
        c["base"].push_back(v);
      // The planners' search priors, so the page draws where the team was told to look.
      const YAML::Node search = YAML::LoadFile(f_.scenario)["planner"]["search"];
      if (search && search.IsSequence()) c["search"] = YAML::Clone(search);
    }
    if (f_.record) n["record"]["output"] = out_ + "/mission.mcap";
    Overrides(&n, {"fusion", "linkmon", "console"});
    nodes_[0].config = write("node-0", n);
  }
  for (const auto& a : scenario_.aircraft) {
    YAML::Node n = CommonConfig(a.id, nodes_[a.id].ip);
    YAML::Node ing = n["ingest"];
    ing["vehicle_id"] = a.id;
    ing["device"] = run_ + "/aircraft-" + std::to_string(a.id) + "-receiver";
    ing["journal"] = run_ + "/ingest-" + std::to_string(a.id) + ".journal";
    for (const auto& e : scenario_.emitters) {
      if (e.wifi_mac.empty()) continue;
      YAML::Node m;
      m["mac"] = e.wifi_mac;
      m["emitter_id"] = e.id;
      ing["wifi_macs"].push_back(m);
    }
    YAML::Node gw = n["gateway"];
    gw["vehicle_id"] = a.id;
    gw["airframe"] = a.airframe.name;
    gw["autopilot"] = a.autopilot;
    gw["origin"]["lat_deg"] = scenario_.origin.lat_deg;
    gw["origin"]["lon_deg"] = scenario_.origin.lon_deg;
    gw["origin"]["alt_m"] = scenario_.origin.alt_m;
    const std::string ap = run_ + "/aircraft-" + std::to_string(a.id) + "-autopilot";
    if (a.autopilot == "serial") gw["serial"]["device"] = ap;
    if (a.autopilot == "can") gw["can"]["socket_path"] = ap;
    if (a.autopilot == "udp") gw["udp"]["remote"] = "@endpoints";  // filled in after the sim starts
    YAML::Node pl = n["planner"];
    pl["vehicle_id"] = a.id;
    pl["order"] = settings_.order;
    for (const auto& [p, id] : prio) pl["priority"].push_back(id);
    pl["comm"] = settings_.comm;
    pl["airframe"] = a.airframe.name;
    pl["altitude_m"] = a.altitude_m;
    pl["base"].push_back(scenario_.base.x());
    pl["base"].push_back(scenario_.base.y());
    pl["base"].push_back(scenario_.base.z());
    pl["rssi_sigma_db"] = scenario_.sigma_db;
    pl["listen_radius_m"] = scenario_.listen_radius_m;
    pl["budget_s"] = settings_.planner_budget_s;
    pl["ga"]["max_evaluations"] = settings_.planner_evaluations;
    pl["ga"]["seed"] = f_.seed;
    n["linkmon"]["vehicle_id"] = a.id;
    Overrides(&n, {"ingest", "gateway", "planner", "linkmon"});
    nodes_[a.id].config = write("node-" + std::to_string(a.id), n);
  }
  {
    YAML::Node n = CommonConfig(kSimNodeId, sim_node_.ip);
    n["clock"] = "system";
    sim_node_.config = write("sim", n);
  }
  if (servers_) {
    for (const auto& [node, id] : {std::pair<uint32_t, int>{0, 0}, {backup_node_, 1}}) {
      YAML::Node n = CommonConfig(node, nodes_[node].ip);
      n["discovery"]["server_id"] = id;
      n["discovery"]["lease_s"] = settings_.discovery_server_lease_s;
      write("discovery-" + std::to_string(id), n);
    }
  }
}

std::vector<std::string> Mission::Prefix(uint32_t node) const {
  if (!mesh_) return {};
  // The node's network namespace, and a PID and mount namespace of the process's own (it is PID
  // 1 there and sees only its own /proc); --kill-child: it dies with its wrapper.
  auto p = node == kSimNodeId ? mesh_->Exec(netns::kSimNode) : mesh_->Exec(node);
  for (const char* a :
       {"unshare", "--pid", "--fork", "--kill-child=SIGTERM", "--mount", "--mount-proc", "--"})
    p.push_back(a);
  return p;
}

void Mission::Start(const std::string& name, std::vector<std::string> argv, uint32_t node_id,
                    bool wait_ready) {
  auto listener = std::make_unique<NotifyListener>(run_ + "/notify-" + name + ".sock");
  ProcessSpec spec;
  spec.name = name;
  if (containers_) {
    // The image's programs and QoS file; the output directory (configs, journals, run directory,
    // PKI, the notify sockets) and the scenario at the same paths as here (docs/containers.md).
    ContainerRun c;
    c.name = containers_->tag() + "-" + name;
    c.netns = "/run/netns/" + mesh_->node(node_id == kSimNodeId ? netns::kSimNode : node_id).ns;
    c.mounts = {out_};
    c.read_only = {fs::absolute(f_.scenario).string()};
    c.env = {{"NOTIFY_SOCKET", listener->path()},
             {"MESHSENSE_QOS_FILE", "/usr/local/share/meshsense/qos/meshsense.xml"}};
    spec.argv = containers_->RunPrefix(c);
    argv[0] = "/usr/local/bin/" + fs::path(argv[0]).filename().string();
  } else {
    spec.argv = Prefix(node_id);
    spec.env["NOTIFY_SOCKET"] = listener->path();
    spec.env["MESHSENSE_QOS_FILE"] = dds::DefaultProfilesFile();
  }
  spec.argv.insert(spec.argv.end(), argv.begin(), argv.end());
  sup_->Start(spec);
  if (wait_ready && !listener->WaitFor("READY=1", settings_.startup_timeout_s))
    throw std::runtime_error(name + " did not report READY within " +
                             std::to_string(settings_.startup_timeout_s) + " s (see " + logs_ +
                             "/" + name + ".log)");
  notify_[name] = std::move(listener);
}

void Mission::StartServers() {
  if (!servers_) return;
  // The primary on the ground station, the backup on an aircraft: before everything else, so
  // every client finds a server at once (a client also keeps pinging one that is not there yet).
  for (const auto& [node, id] : {std::pair<uint32_t, int>{0, 0}, {backup_node_, 1}}) {
    const std::string name =
        (node == 0 ? std::string("ground") : "aircraft-" + std::to_string(node)) + "-discovery";
    (id == 0 ? primary_name_ : backup_name_) = name;
    services_[name] = {node, "discovery"};
    Start(name,
          {Bin("meshsense-discovery"), "--config",
           cfg_dir_ + "/discovery-" + std::to_string(id) + ".yaml", "--node-id",
           std::to_string(node)},
          node, true);
  }
}

void Mission::WaitForTeam() {
  // Every planner has matched the plan writer of every planner (its own included).
  const double t0 = MonotonicS();
  const uint64_t team = scenario_.aircraft.size();
  bool complete = false;
  while (!g_interrupted.load()) {
    const auto h = obs_->Health();
    complete = true;
    for (const auto& a : scenario_.aircraft) {
      auto it = h.find({a.id, "planner"});
      if (it == h.end() || !it->second.count("plan_writers") ||
          it->second.at("plan_writers") < team)
        complete = false;
    }
    if (complete || MonotonicS() - t0 >= settings_.discovery_wait_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // polling the observer's health
  }
  const double waited = MonotonicS() - t0;
  startup_ = {{"discovery", servers_ ? "server" : (mesh_ ? "peers" : "loopback")},
              {"team_discovered", complete},
              {"discovery_wait_s", waited}};
  if (servers_) startup_["servers"] = {{"primary", primary_name_}, {"backup", backup_name_}};
  if (!complete)
    spdlog::warn(
        "the planners had not all matched each other's plans after {:.1f} s: flying anyway",
        waited);
}

void Mission::StartSim() {
  // Epoch-aligned start, a little in the future so every service is up before planning starts.
  start_ns_ = (WallNowNs() / 5'000'000'000LL + 1) * 5'000'000'000LL;
  const double drain_sim = settings_.drain_margin_sim_s + settings_.drain_max_wall_s * f_.speed;
  std::vector<std::string> argv = {Bin("meshsense-sim"),
                                   "--config",
                                   sim_node_.config,
                                   "--node-id",
                                   std::to_string(kSimNodeId),
                                   "--scenario",
                                   fs::absolute(f_.scenario).string(),
                                   "--speed",
                                   std::to_string(f_.speed),
                                   "--run-dir",
                                   run_,
                                   "--start-ns",
                                   std::to_string(start_ns_),
                                   "--duration",
                                   std::to_string(duration_s_ + drain_sim),
                                   "--receivers-off-after",
                                   std::to_string(duration_s_),
                                   "--udp-host",
                                   sim_node_.ip,
                                   "--hold-until",
                                   run_ + "/go"};
  if (f_.seed_given) argv.insert(argv.end(), {"--seed", std::to_string(f_.seed)});
  Start("sim", argv, kSimNodeId, true);
  std::ifstream in(run_ + "/endpoints.json");
  if (!in) throw std::runtime_error("the simulator wrote no " + run_ + "/endpoints.json");
  in >> endpoints_;
}

void Mission::StartNodes() {
  // The sim chose the UDP ports and wrote each gateway's connection (endpoints.json): merge it.
  for (const auto& a : scenario_.aircraft) {
    json gw;
    for (const auto& e : endpoints_["aircraft"])
      if (e.value("id", 0u) == a.id) gw = e.value("gateway", json::object());
    if (a.autopilot != "udp" || !gw.contains("udp")) continue;
    YAML::Node n = YAML::LoadFile(nodes_[a.id].config);
    n["gateway"]["udp"]["remote"] = gw["udp"].value("remote", "");
    n["gateway"]["udp"]["local"] = mesh_ ? nodes_[a.id].ip + ":0" : gw["udp"].value("local", "");
    YAML::Emitter em;
    em << n;
    std::ofstream(nodes_[a.id].config) << em.c_str() << "\n";
  }
  auto svc = [&](uint32_t node, const std::string& service) {
    const std::string name =
        (node == 0 ? std::string("ground") : "aircraft-" + std::to_string(node)) + "-" + service;
    services_[name] = {node, service};
    Start(name,
          {Bin("meshsense-" + service), "--config", nodes_[node].config, "--node-id",
           std::to_string(node)},
          node, true);
  };
  svc(0, "fusion");
  svc(0, "linkmon");
  if (console_) {
    svc(0, "console");
    StartConsole();
  }
  if (f_.record) svc(0, "record");
  for (const auto& a : scenario_.aircraft) {
    svc(a.id, "gateway");
    svc(a.id, "ingest");
    svc(a.id, "planner");
    svc(a.id, "linkmon");
  }
}

void Mission::UpdateMesh(bool perfect) {
  if (!mesh_) return;
  // The truth link qualities between every pair of nodes (ground station first, then the
  // aircraft in the router's order); a partitioned node has none.
  const auto& ids = router_->nodes();
  const auto latest = obs_->LatestPositions();
  std::vector<mesh::MeshPosition> pos;
  for (uint32_t id : ids) {
    Eigen::Vector3d at = scenario_.base;
    if (id != 0) {
      for (const auto& a : scenario_.aircraft)
        if (a.id == id) at = Eigen::Vector3d(a.x_m, a.y_m, a.altitude_m);
      if (auto it = latest.find(id); it != latest.end()) at = it->second;
    }
    pos.push_back({id, at});
  }
  const int n = static_cast<int>(ids.size());
  Eigen::MatrixXd beta = mesh::LinkBetas(pos, scenario_.link);
  if (perfect || settings_.comm == "perfect")
    beta = Eigen::MatrixXd::Ones(n, n) - Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i)
    if (partitioned_ != 0 && ids[i] == partitioned_) beta.row(i).setZero(), beta.col(i).setZero();
  // Routes like B.A.T.M.A.N.'s from the link qualities (with hysteresis), installed as IP routes
  // in every namespace; each link drops 1 - beta of what crosses it.
  router_->Update(beta);
  std::map<uint32_t, std::map<uint32_t, uint32_t>> next_hop;
  std::map<std::pair<uint32_t, uint32_t>, double> drops;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      next_hop[ids[i]][ids[j]] = router_->NextHop(ids[i], ids[j]);
      if (beta(i, j) < 1.0) drops[{ids[i], ids[j]}] = 1.0 - beta(i, j);
    }
  netns::Mesh::Traffic traffic;
  try {
    mesh_->SetRoutes(next_hop);  // rewrites only what changed
    traffic = mesh_->SetLinkDrops(drops);
  } catch (const std::exception& e) {
    spdlog::warn("mesh update failed: {}", e.what());
  }
  // The log: the state from now on (route delivery, hops, links) and what crossed the mesh since
  // the previous entry (under that entry's state).
  json d = {{"t", static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9}};
  for (const auto& a : scenario_.aircraft) {
    const std::string v = std::to_string(a.id);
    d["beta"][v] = router_->RouteDelivery(a.id, 0);
    d["hops"][v] = router_->Hops(a.id, 0);
    d["route"][v] = router_->Route(a.id, 0);
    // The direct link alone (what the aircraft would have without relays).
    const int i = static_cast<int>(std::find(ids.begin(), ids.end(), a.id) - ids.begin());
    d["direct"][v] = beta(i, 0);
    if (auto s = traffic.sent.find({a.id, 0}); s != traffic.sent.end())
      d["e2e"][v] = {s->second, traffic.received[{a.id, 0}]};
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      d["links"][std::to_string(ids[i]) + "-" + std::to_string(ids[j])] = beta(i, j);
  for (const auto& [link, c] : traffic.links)
    if (c.accepted + c.dropped > 0)
      d["rx"][std::to_string(link.first) + ">" + std::to_string(link.second)] = {c.accepted,
                                                                                 c.dropped};
  d["route_changes"] = router_->changes();
  drops_log_.push_back(d);
}

bool Mission::Drained() const {
  // Every measurement each aircraft journalled (its ingest's last seq) is held by fusion and
  // nothing is missing: the backfill is complete.
  const auto d = obs_->Deliveries();
  for (const auto& a : scenario_.aircraft) {
    const uint64_t taken = obs_->Counter(a.id, "ingest", "last_seq");
    auto it = d.find(a.id);
    if (taken == 0) continue;  // an aircraft that never heard anything
    if (it == d.end() || it->second.held < taken || it->second.missing > 0) return false;
  }
  return true;
}

void Mission::Progress(bool final_line) {
  const double t = static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9;
  std::ostringstream os;
  os << "mission t=" << std::lround(std::max(0.0, t)) << "/" << std::lround(duration_s_) << " s";
  const auto est = obs_->Estimates();
  for (const auto& e : scenario_.emitters) {
    auto it = est.find(e.id);
    if (it == est.end() || it->second.empty()) {
      os << " | emitter " << e.id << ": no estimate";
      continue;
    }
    const auto& s = it->second.back();
    os << " | emitter " << e.id << ": "
       << std::lround(std::hypot(s.mean[0] - e.x_m, s.mean[1] - e.y_m)) << " m ("
       << (s.batch ? "batch" : "ukf") << ", " << s.measurements << ")";
  }
  const uint64_t fused_live = obs_->Counter(0, "fusion", "fused_live");
  const auto deliveries = obs_->Deliveries();
  for (const auto& a : scenario_.aircraft) {
    const uint64_t m = obs_->Counter(a.id, "ingest", "last_seq");
    auto dv = deliveries.find(a.id);
    const uint64_t live = dv == deliveries.end() ? 0 : dv->second.live;
    os << " | aircraft " << a.id << ": " << m << " taken";
    if (m > 0 && live > 0)
      os << ", " << std::lround(100.0 * static_cast<double>(live) / static_cast<double>(m))
         << "% live";
  }
  os << " | fused " << obs_->Counter(0, "fusion", "held") << " (" << fused_live << " live)";
  if (sup_->restarts() > 0) os << " | restarts " << sup_->restarts();
  std::fprintf(stderr, "%s%s\n", os.str().c_str(), final_line ? " [end]" : "");
}

int Mission::Run() {
  started_wall_ = MonotonicS();
  Prepare();
  sup_->on_exit = [](const std::string& name, int code) {
    if (code != 0) spdlog::warn("{} exited with status {}", name, code);
  };
  std::fprintf(
      stderr,
      "mission: %s, %zu aircraft, %zu emitters, %s mesh, %.0fx, %.0f s of sim time, out %s\n",
      scenario_.name.c_str(), scenario_.aircraft.size(), scenario_.emitters.size(), f_.mesh.c_str(),
      f_.speed, duration_s_, out_.c_str());
  {
    dds::DdsOptions o;
    o.domain_id = domain_;
    o.node_id = kMonitorNodeId;
    o.name = "meshsense-mission";
    if (mesh_) {
      o.shm = false;
      o.interfaces = {sim_node_.ip};
      if (servers_) {
        o.discovery_server = nodes_.at(0).ip;
        o.discovery_server_backup = nodes_.at(backup_node_).ip;
      } else {
        for (const auto& [id, n] : nodes_) o.peers.push_back(n.ip);
        o.peers.push_back(sim_node_.ip);
        o.max_initial_peers = 8;
      }
    }
    if (settings_.security) {
      const std::string me = pki_ + "/node-" + std::to_string(kMonitorNodeId);
      o.security_ca = pki_ + "/ca.pem";
      o.security_cert = me + "/cert.pem";
      o.security_key = me + "/key.pem";
      o.security_governance = pki_ + "/governance.p7s";
      o.security_permissions = me + "/permissions.p7s";
      o.security_crl = pki_ + "/crl.pem";
    }
    participant_ = std::make_unique<dds::Participant>(o);
    obs_ = std::make_unique<Observer>(*participant_);
  }
  StartServers();
  StartSim();
  StartNodes();
  // The sim held its clock at the start while the services came up (on a busy machine that takes
  // seconds of wall time, which at 10x would be a minute of flight with nobody planning), and
  // holds it until the team has discovered itself: over a lossy mesh discovery takes long, and a
  // planner that has not matched the plans of the aircraft before it extrapolates them. Then the
  // mesh gets its first links and routes, and the flight starts.
  WaitForTeam();
  UpdateMesh(false);
  std::ofstream(run_ + "/go") << "go\n";
  std::fprintf(stderr, "mission: %d processes up in %.1f s, flight started\n", sup_->started(),
               MonotonicS() - started_wall_);

  std::mt19937_64 rng(f_.seed * 7919 + 17);
  double next_progress = MonotonicS();
  double next_mesh_wall = 0;
  int64_t next_mesh_sim = 0;
  double next_fault_sim = 30;
  const int64_t end_ns = start_ns_ + static_cast<int64_t>(duration_s_ * 1e9);
  std::string outcome = "completed";
  while (!g_interrupted.load()) {
    sup_->Poll();
    const int64_t now = obs_->sim_now_ns();
    if (now >= end_ns) break;
    if (!sup_->Running("sim")) {
      outcome = "the simulator stopped early";
      break;
    }
    if (now >= next_mesh_sim && MonotonicS() >= next_mesh_wall) {
      // Counters at every mesh update, for the report's time series (what arrived live while
      // which links held).
      json c = {{"t", static_cast<double>(now - start_ns_) * 1e-9}};
      const auto d = obs_->Deliveries();
      for (const auto& a : scenario_.aircraft) {
        const std::string v = std::to_string(a.id);
        c["taken"][v] = obs_->Counter(a.id, "ingest", "last_seq");
        auto it = d.find(a.id);
        c["live"][v] = it == d.end() ? 0 : it->second.live;
      }
      counters_log_.push_back(c);
      UpdateMesh(false);
      next_mesh_sim = now + static_cast<int64_t>(settings_.mesh_update_s * 1e9);
      next_mesh_wall = MonotonicS() + 0.25;
    }
    if (f_.soak) {
      EndPartitionIfDue();
      CheckRecoveries();
      const double t = static_cast<double>(now - start_ns_) * 1e-9;
      if (!f_.faults.empty() && t >= next_fault_sim) {
        InjectFault(rng);
        next_fault_sim = t + std::uniform_real_distribution<double>(30.0, 60.0)(rng);
      }
    }
    if (MonotonicS() >= next_progress) {
      Progress(false);
      next_progress = MonotonicS() + 2.0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the launcher's polling period
  }
  // Drain: the aircraft are back in range (links perfect), receivers are off; backfill completes.
  if (partitioned_ != 0) EndPartition();
  UpdateMesh(true);
  const double drain_start = MonotonicS();
  if (!g_interrupted.load()) {
    std::fprintf(stderr, "mission: flight over, draining (links restored, waiting for backfill)\n");
    while (!g_interrupted.load() && MonotonicS() - drain_start < settings_.drain_max_wall_s) {
      sup_->Poll();
      CheckRecoveries();
      if (Drained()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // One more batch period so the final batch estimate includes the backfilled measurements.
    const int64_t settle_until = obs_->sim_now_ns() + 10'000'000'000LL;
    const double wall_cap = MonotonicS() + 20;
    while (obs_->sim_now_ns() < settle_until && MonotonicS() < wall_cap) {
      sup_->Poll();
      CheckRecoveries();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  Progress(true);
  if (g_interrupted.load()) outcome = "interrupted";
  if (f_.record) sup_->Stop("ground-record");  // mission.mcap complete before the report
  WriteReport(outcome);
  const int killed = sup_->StopAll(5.0);
  console_forward_.reset();
  if (killed > 0) spdlog::warn("{} processes had to be killed", killed);
  if (containers_) {
    // Every container should be gone with its client (--rm); what is left is reported, then
    // removed.
    const auto left = containers_->Left();
    containers_->RemoveAll();
    for (const char* file : {"/report.json", "/soak.json"}) {
      std::ifstream in(out_ + file);
      if (!in) continue;
      json j = json::parse(in, nullptr, false);
      if (j.is_discarded()) continue;
      j["containers"] = {{"engine", "podman"},
                         {"image", containers_->image()},
                         {"started", sup_->started() + sup_->restarts()},
                         {"left_after_stop", left.size()}};
      std::ofstream(out_ + file) << j.dump(2) << "\n";
    }
  }
  obs_.reset();
  participant_.reset();
  std::fprintf(
      stderr,
      "mission: report in %s/report.json, pictures %s/{mission,errors,links}.png, logs %s\n",
      out_.c_str(), out_.c_str(), logs_.c_str());
  return outcome == "completed" ? 0 : 1;
}

void Mission::PrepareConsole() {
  if (f_.console.empty()) return;
  std::string error;
  console_ = console::ParseListen(f_.console, &error);
  if (!console_) throw ConfigError("--console: " + error);
  // With the emulated mesh the ground node has a network namespace of its own: listen here (the
  // host's namespace, still this thread's) and forward into it. Nothing leaves this machine.
  if (f_.mesh == "netns")
    console_forward_ = std::make_unique<netns::TcpForward>(console_->host, console_->port);
}

void Mission::StartConsole() {
  if (console_forward_)
    console_forward_->Start("/run/netns/" + mesh_->node(0).ns, "127.0.0.1", console_->port);
  std::fprintf(stderr, "mission: console on http://%s:%d/\n", console_->host.c_str(),
               console_->port);
}

void Mission::EndPartitionIfDue() {
  if (partitioned_ != 0 && obs_->sim_now_ns() >= partition_end_ns_) {
    EndPartition();
    UpdateMesh(false);
  }
}

void Mission::EndPartition() {
  fault_log_.push_back({{"t", static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9},
                        {"fault", disconnected_ ? "disconnect_end" : "partition_end"},
                        {"node", partitioned_}});
  if (disconnected_) {
    try {
      mesh_->SetLinkUp(partitioned_, true);
    } catch (const std::exception& e) {
      spdlog::error("reconnecting node {} failed: {}", partitioned_, e.what());
    }
  }
  // Recovered when fusion holds more of the aircraft's measurements than now (live or
  // backfilled: its data flows again), or holds all it took. An aircraft that flies out of
  // everyone's range after its links are back recovers in the drain, when every link is restored
  // (`recovered_in_drain`). One still waiting at the report did not recover.
  for (auto& p : pending_)
    if (p.node == partitioned_ && p.service.empty() && p.since_ns == 0) {
      p.since_ns = obs_->sim_now_ns();
      const auto d = obs_->Deliveries();
      auto it = d.find(p.node);
      p.baseline = it == d.end() ? 0 : it->second.held;
    }
  partitioned_ = 0;
  disconnected_ = false;
}

void Mission::WatchRecovery(size_t entry, uint32_t node, const std::string& service) {
  uint64_t base = service.empty() ? 0 : obs_->Instances(node, service);
  pending_.push_back({entry, node, service, base, service.empty() ? 0 : obs_->sim_now_ns()});
}

void Mission::CheckRecoveries() {
  const int64_t now = obs_->sim_now_ns();
  std::map<uint32_t, DeliverySample> d;
  bool have_d = false;
  for (auto it = pending_.begin(); it != pending_.end();) {
    bool done = false;
    if (!it->service.empty()) {
      done = obs_->Instances(it->node, it->service) > it->baseline;
      if (done && it->server) {
        // A restarted server has reconnected once it knows every live participant: one client per
        // running process (its own process's included), the launcher's observer, and the other
        // server if it runs.
        uint64_t live = 1;
        for (const auto& n : sup_->Names()) live += sup_->Running(n);
        if (sup_->Running(it->node == 0 ? backup_name_ : primary_name_)) ++live;
        done = obs_->Counter(it->node, it->service, "server_participants") >= live;
      }
    } else if (it->since_ns > 0) {  // the partition or disconnect has ended
      if (!have_d) d = obs_->Deliveries(), have_d = true;
      auto x = d.find(it->node);
      const uint64_t taken = obs_->Counter(it->node, "ingest", "last_seq");
      done = x != d.end() &&
             (x->second.held > it->baseline || (x->second.held >= taken && x->second.missing == 0));
    }
    if (done) {
      auto& f = fault_log_[it->entry];
      f["recovered_s"] = static_cast<double>(now - it->since_ns) * 1e-9;
      // A Discovery Server's reconnection: from its restart (after the hold) to knowing everyone.
      if (f.value("fault", "") == "discovery")
        f["reconnect_s"] =
            std::max(0.0, f["recovered_s"].get<double>() - f.value("held_down_s", 0.0));
      if (now >= start_ns_ + static_cast<int64_t>(duration_s_ * 1e9))
        fault_log_[it->entry]["recovered_in_drain"] = true;
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

void Mission::InjectFault(std::mt19937_64& rng) {
  const double t = static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9;
  // The kinds that apply now: a partition needs the emulated mesh and none already on; a
  // `discovery` fault needs the Discovery Servers (the emulated mesh's default) and the primary up.
  // A disconnect takes an aircraft whose autopilot is not on the network (the sim's UDP
  // autopilot is physics, not radio, and would be cut with it).
  std::vector<uint32_t> wired;
  for (const auto& a : scenario_.aircraft)
    if (a.autopilot != "udp") wired.push_back(a.id);
  std::vector<std::string> kinds;
  for (const auto& k : f_.faults) {
    if (k == "kill") kinds.push_back(k);
    if (k == "partition" && mesh_ && partitioned_ == 0) kinds.push_back(k);
    if (k == "disconnect" && mesh_ && partitioned_ == 0 && !wired.empty()) kinds.push_back(k);
    if (k == "discovery" && servers_ && sup_->Running(primary_name_)) kinds.push_back(k);
  }
  if (kinds.empty()) return;
  const std::string kind = kinds[std::uniform_int_distribution<size_t>(0, kinds.size() - 1)(rng)];
  json entry = {{"t", t}, {"fault", kind}};
  if (kind == "discovery") {
    // The primary server down for 30 s of sim time: clients keep what they discovered and find
    // newcomers through the backup; recovered when the restarted primary knows as many
    // participants as before (docs/deployment.md "Discovery Server").
    const uint64_t knew = obs_->Counter(0, "discovery", "server_participants");
    sup_->HoldRestart(primary_name_, 30.0 / f_.speed);
    if (containers_) {
      entry["container"] = containers_->tag() + "-" + primary_name_;
      containers_->Kill(entry["container"]);
    } else {
      sup_->Kill(primary_name_, SIGKILL);
    }
    entry["process"] = primary_name_;
    entry["held_down_s"] = 30.0;
    entry["participants_known_before"] = knew;
    WatchRecovery(fault_log_.size(), 0, "discovery");
    pending_.back().server = true;
  } else if (kind == "kill") {
    auto names = sup_->Names();
    names.erase(std::remove(names.begin(), names.end(), "sim"), names.end());
    // The first kill takes a planner and keeps it down for 15 s, so the gateway's plan-ran-out
    // loiter is exercised in every soak; later ones any service, restarted with backoff.
    if (kills_ == 0) {
      std::vector<std::string> planners;
      for (const auto& n : names)
        if (n.size() > 8 && n.compare(n.size() - 8, 8, "-planner") == 0) planners.push_back(n);
      if (!planners.empty()) names = planners;
    }
    const std::string victim =
        names[std::uniform_int_distribution<size_t>(0, names.size() - 1)(rng)];
    if (kills_ == 0) {
      // Held down past the plan's horizon (10 s of sim time, and some), so its plan runs out.
      const double hold_wall_s = 15.0 / f_.speed;
      sup_->HoldRestart(victim, hold_wall_s);
      entry["held_down_s"] = 15.0;
    }
    if (containers_) {
      // A container kill: the engine SIGKILLs the service; its client exits and the supervisor
      // starts a new container, as an engine's restart policy would.
      entry["container"] = containers_->tag() + "-" + victim;
      containers_->Kill(entry["container"]);
    } else {
      sup_->Kill(victim, SIGKILL);
    }
    ++kills_;
    entry["process"] = victim;
    const auto& [node, service] = services_.at(victim);
    WatchRecovery(fault_log_.size(), node, service);
  } else {
    std::vector<uint32_t> ids;
    for (const auto& a : scenario_.aircraft) ids.push_back(a.id);
    if (kind == "disconnect") ids = wired;
    partitioned_ = ids[std::uniform_int_distribution<size_t>(0, ids.size() - 1)(rng)];
    const double len = std::uniform_real_distribution<double>(20.0, 40.0)(rng);
    partition_end_ns_ = obs_->sim_now_ns() + static_cast<int64_t>(len * 1e9);
    if (kind == "disconnect") {
      disconnected_ = true;
      try {
        mesh_->SetLinkUp(partitioned_, false);
      } catch (const std::exception& e) {
        spdlog::error("disconnecting node {} failed: {}", partitioned_, e.what());
      }
    }
    UpdateMesh(false);
    entry["node"] = partitioned_;
    entry["duration_s"] = len;
    WatchRecovery(fault_log_.size(), partitioned_, "");
  }
  ++faults_injected_;
  fault_log_.push_back(entry);
  spdlog::info("fault at t={:.0f} s: {}", t, entry.dump());
}

void Mission::WriteReport(const std::string& outcome) {
  ReportInput in;
  in.scenario = &scenario_;
  in.mesh = f_.mesh;
  in.start_ns = start_ns_;
  in.duration_s = duration_s_;
  in.truth = obs_->Truth();
  in.estimates = obs_->Estimates();
  in.links = obs_->Links();
  in.plans = obs_->Plans();
  in.health = obs_->Health();
  in.deliveries = obs_->Deliveries();
  in.processes = sup_->started();
  in.restarts = sup_->restarts();
  in.drops = drops_log_;
  in.counters = counters_log_;
  in.outcome = outcome;
  in.total = [this](uint32_t n, const std::string& svc, const std::string& c) {
    return obs_->CounterTotal(n, svc, c);
  };
  for (const auto& f : fault_log_)
    if (f.value("fault", "") == "partition" || f.value("fault", "") == "disconnect")
      in.partitions.emplace_back(f["t"].get<double>(),
                                 f["t"].get<double>() + f["duration_s"].get<double>());
  json report = BuildReport(in);
  report["startup"] = startup_;
  if (f_.record) {
    std::error_code ec;
    const auto bytes = fs::file_size(out_ + "/mission.mcap", ec);
    report["recording"] = "mission.mcap";  // docs/operations.md: replay it with meshsense-replay
    report["recording_bytes"] = ec ? 0 : bytes;
  }
  std::ofstream(out_ + "/report.json") << report.dump(2) << "\n";
  std::ofstream(out_ + "/timeseries.json") << BuildTimeSeries(in).dump() << "\n";
  if (f_.soak) {
    // Warm-up: the first minute, or the first fifth of a long soak (pools, discovery, the batch
    // smoothers reaching their summarised size, docs/estimation.md).
    const int64_t warmup_ns =
        std::max<int64_t>(60'000'000'000LL, static_cast<int64_t>(duration_s_ * 0.2e9));
    json soak =
        BuildSoakReport(in, faults_injected_, fault_log_, obs_->Memory(start_ns_ + warmup_ns),
                        obs_->SolveTimes(), start_ns_ + warmup_ns);
    json skipped = json::object();
    for (const auto& k : f_.faults)
      if (k == "discovery" && !servers_)
        skipped[k] = mesh_ ? "no Discovery Server to kill: mission.discovery is peers"
                           : "no Discovery Server to kill: --mesh ideal discovers on loopback";
      else if ((k == "partition" || k == "disconnect") && !mesh_)
        skipped[k] = "no emulated mesh (--mesh ideal)";
    soak["faults_not_applicable"] = skipped;
    // Recovery (docs/mission.md, "Soak"): a killed service's next instance reporting health; a
    // partitioned or disconnected aircraft's measurements reaching fusion again after its links are
    // back.
    int recovered = 0, unrecovered = 0;
    double worst = 0;
    for (const auto& f : fault_log_) {
      const std::string k = f.value("fault", "");
      if (k != "kill" && k != "partition" && k != "disconnect" && k != "discovery") continue;
      if (f.contains("recovered_s")) {
        ++recovered;
        worst = std::max(worst, f["recovered_s"].get<double>());
      } else {
        ++unrecovered;
      }
    }
    soak["faults_recovered"] = recovered;
    soak["faults_unrecovered"] = unrecovered;
    soak["recovery_s_max"] = worst;
    std::ofstream(out_ + "/soak.json") << soak.dump(2) << "\n";
  }
  // Debian's interpreter, which sees Debian's matplotlib (a pyenv or venv python3 on PATH may not).
  const std::string py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const auto r = netns::RunCommand({py, PlotScript(), out_});
  if (r.exit_code != 0) spdlog::warn("pictures failed: {}", r.output);
}

}  // namespace

int RunMission(const MissionFlags& flags) {
  signal(SIGINT, [](int) { g_interrupted.store(true); });
  signal(SIGTERM, [](int) { g_interrupted.store(true); });
  Mission m(flags);
  return m.Run();
}

}  // namespace meshsense::mission
