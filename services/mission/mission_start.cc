// Mission: starting the processes of a mission (docs/mission.md): the command prefix of a node's
// namespace or container, the discovery servers, the simulator, each node's services and the
// console.
#include "mission_internal.h"

namespace meshsense::mission {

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

}  // namespace meshsense::mission
