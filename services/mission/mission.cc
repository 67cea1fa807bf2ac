#include "mission_internal.h"

namespace meshsense::mission {

namespace {
std::atomic<bool> g_interrupted{false};
}  // namespace

std::string Bin(const std::string& name) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return (self.parent_path() / name).string();
}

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
    netns::EnterNetworkNamespace("/run/netns/" + mesh_->node(netns::kSimNode).ns,
                                 "the simulator's namespace");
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
    if (mesh_) {
      // What the ground station hears, over the mesh (ground_watch.h): a kill's recovery where it
      // matters. Made before the ground's services start, like the launcher's own participant.
      dds::DdsOptions g = o;
      g.name = "meshsense-mission-ground";
      g.interfaces = {nodes_.at(0).ip};
      ground_ = std::make_unique<GroundWatch>(g, "/run/netns/" + mesh_->node(0).ns);
    }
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
    // A soak also waits, within the same bound, for every killed service to be heard again, by
    // the launcher and by the ground (`recovered_in_drain`): with every link perfect a restarted
    // service that is still unheard is stuck, not out of range.
    auto kills_pending = [&] {
      for (const auto& p : pending_)
        if (!p.service.empty()) return true;
      return !ground_pending_.empty();
    };
    while (!g_interrupted.load() && MonotonicS() - drain_start < settings_.drain_max_wall_s) {
      sup_->Poll();
      CheckRecoveries();
      if (Drained() && !kills_pending()) break;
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
  ground_.reset();
  obs_.reset();
  participant_.reset();
  std::fprintf(
      stderr,
      "mission: report in %s/report.json, pictures %s/{mission,errors,links}.png, logs %s\n",
      out_.c_str(), out_.c_str(), logs_.c_str());
  return outcome == "completed" ? 0 : 1;
}

int RunMission(const MissionFlags& flags) {
  signal(SIGINT, [](int) { g_interrupted.store(true); });
  signal(SIGTERM, [](int) { g_interrupted.store(true); });
  Mission m(flags);
  return m.Run();
}

}  // namespace meshsense::mission
