#include "discovery_traffic.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "common/dds/endpoint.h"
#include "common/dds/participant.h"
#include "common/dds/topics.h"
#include "common/netns/command.h"
#include "common/netns/mesh.h"
#include "common/process/supervisor.h"

namespace meshsense::mission {

namespace fs = std::filesystem;
using json = nlohmann::json;
using process::ProcessSpec;
using process::Supervisor;

namespace {

// Fast DDS's well-known ports (RTPS 2.x, PB 7400, DG 250): a participant's unicast metatraffic
// port is PB + DG * domain + 10 + 2 * id (even), its user-data port the odd one after it.
int PortBase(int domain) { return 7400 + 250 * domain; }

// The endpoints of one meshsense service, by the participant's index on its node (gateway,
// ingest, planner, linkmon in turn), so the matching the servers relay is the system's own.
struct Endpoints {
  std::vector<std::unique_ptr<dds::Writer<msg::ServiceHealth>>> health;
  std::unique_ptr<dds::Writer<msg::VehicleState>> state_w;
  std::unique_ptr<dds::Writer<msg::RssiMeasurement>> rssi_w;
  std::unique_ptr<dds::Writer<msg::Plan>> plan_w;
  std::unique_ptr<dds::Writer<msg::Heartbeat>> heartbeat_w;
  std::unique_ptr<dds::Writer<msg::LinkStatus>> link_w;
  std::unique_ptr<dds::Reader<msg::VehicleState>> state_r;
  std::unique_ptr<dds::Reader<msg::Plan>> plan_r;
  std::unique_ptr<dds::Reader<msg::TargetEstimate>> estimate_r;
  std::unique_ptr<dds::Reader<msg::BackfillRequest>> backfill_r;
  std::unique_ptr<dds::Reader<msg::Heartbeat>> heartbeat_r;
  std::unique_ptr<dds::Reader<msg::SimClock>> clock_r;

  Endpoints(dds::Participant& p, int role) {
    health.push_back(std::make_unique<dds::Writer<msg::ServiceHealth>>(p));
    clock_r = std::make_unique<dds::Reader<msg::SimClock>>(p);
    switch (role % 4) {
      case 0:  // gateway
        state_w = std::make_unique<dds::Writer<msg::VehicleState>>(p);
        plan_r = std::make_unique<dds::Reader<msg::Plan>>(p);
        break;
      case 1:  // ingest
        rssi_w = std::make_unique<dds::Writer<msg::RssiMeasurement>>(p);
        state_r = std::make_unique<dds::Reader<msg::VehicleState>>(p);
        backfill_r = std::make_unique<dds::Reader<msg::BackfillRequest>>(p);
        break;
      case 2:  // planner
        plan_w = std::make_unique<dds::Writer<msg::Plan>>(p);
        plan_r = std::make_unique<dds::Reader<msg::Plan>>(p);
        state_r = std::make_unique<dds::Reader<msg::VehicleState>>(p);
        estimate_r = std::make_unique<dds::Reader<msg::TargetEstimate>>(p);
        break;
      default:  // linkmon
        heartbeat_w = std::make_unique<dds::Writer<msg::Heartbeat>>(p);
        link_w = std::make_unique<dds::Writer<msg::LinkStatus>>(p);
        heartbeat_r = std::make_unique<dds::Reader<msg::Heartbeat>>(p);
        break;
    }
  }
  /// Remote and local endpoints matched (writers' readers plus readers' writers).
  int Matched() const {
    int n = 0;
    for (const auto& h : health) n += h->Matched();
    if (state_w) n += state_w->Matched();
    if (rssi_w) n += rssi_w->Matched();
    if (plan_w) n += plan_w->Matched();
    if (heartbeat_w) n += heartbeat_w->Matched();
    if (link_w) n += link_w->Matched();
    if (state_r) n += state_r->Matched();
    if (plan_r) n += plan_r->Matched();
    if (estimate_r) n += estimate_r->Matched();
    if (backfill_r) n += backfill_r->Matched();
    if (heartbeat_r) n += heartbeat_r->Matched();
    if (clock_r) n += clock_r->Matched();
    return n;
  }
};

struct Bytes {
  uint64_t meta_tx = 0, data_tx = 0, meta_rx = 0, data_rx = 0;
};

std::string Ruleset(int domain) {
  const int lo = PortBase(domain), hi = PortBase(domain) + 249;
  const std::string range = std::to_string(lo) + "-" + std::to_string(hi);
  std::string r = "table inet msdt {\n";
  for (const char* c : {"meta_tx", "data_tx", "meta_rx", "data_rx"})
    r += std::string("  counter ") + c + " {}\n";
  for (const auto& [chain, hook, dir] :
       {std::tuple<const char*, const char*, const char*>{"out", "output", "tx"},
        {"in", "input", "rx"}}) {
    r += std::string("  chain ") + chain + " {\n    type filter hook " + hook +
         " priority 0; policy accept;\n";
    r += std::string("    udp dport 11811 counter name meta_") + dir + " accept\n";
    r += "    udp dport " + range + " udp dport & 1 == 0 counter name meta_" + dir + " accept\n";
    r += "    udp dport " + range + " counter name data_" + dir + " accept\n  }\n";
  }
  return r + "}\n";
}

Bytes ReadCounters(const netns::Mesh& mesh, uint32_t node) {
  auto argv = mesh.Exec(node);
  for (const char* a : {"nft", "list", "counters", "table", "inet", "msdt"}) argv.push_back(a);
  const std::string out = netns::RunChecked(argv);
  Bytes b;
  static const std::regex re(R"(counter (\w+) \{\s*packets \d+ bytes (\d+))");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator();
       ++it) {
    const std::string name = (*it)[1];
    const uint64_t v = std::stoull((*it)[2]);
    if (name == "meta_tx") b.meta_tx = v;
    if (name == "data_tx") b.data_tx = v;
    if (name == "meta_rx") b.meta_rx = v;
    if (name == "data_rx") b.data_rx = v;
  }
  return b;
}

std::string Self() { return fs::read_symlink("/proc/self/exe").string(); }

}  // namespace

int RunDiscoveryProbe(const DiscoveryProbeFlags& f) {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);  // before DDS starts its threads
  dds::DdsOptions base;
  base.domain_id = static_cast<uint32_t>(f.domain);
  base.node_id = static_cast<uint32_t>(f.node);
  base.shm = false;
  base.interfaces = {f.ip};
  base.peers = f.peers;
  base.max_initial_peers = static_cast<uint32_t>(f.participants + 2);
  base.discovery_server = f.primary;
  base.discovery_server_backup = f.backup;
  std::unique_ptr<dds::Participant> server;
  if (f.server_id >= 0) {
    dds::DdsOptions s = base;
    s.discovery_server_id = f.server_id;
    s.name = "discovery-" + std::to_string(f.server_id);
    server = std::make_unique<dds::Participant>(s);
  }
  std::vector<std::unique_ptr<dds::Participant>> parts;
  std::vector<std::unique_ptr<Endpoints>> eps;
  for (int i = 0; i < f.participants; ++i) {
    dds::DdsOptions o = base;
    o.name = "probe-" + std::to_string(f.node) + "-" + std::to_string(i);
    parts.push_back(std::make_unique<dds::Participant>(o));
    eps.push_back(std::make_unique<Endpoints>(*parts.back(), i));
  }
  int sig = 0;
  sigwait(&stop, &sig);
  json st = {{"node", f.node}, {"participants", json::array()}, {"matched", json::array()}};
  for (size_t i = 0; i < parts.size(); ++i) {
    st["participants"].push_back(parts[i]->Participants());
    st["matched"].push_back(eps[i]->Matched());
  }
  if (server) st["server_knows"] = server->Participants();
  if (!f.status.empty()) std::ofstream(f.status) << st.dump() << "\n";
  return 0;
}

int RunDiscoveryTraffic(const DiscoveryTrafficFlags& f) {
  if (geteuid() != 0) throw std::runtime_error("discovery-traffic needs root (network namespaces)");
  if (f.nodes < 2 || f.per_node < 1) throw std::runtime_error("needs >= 2 nodes, >= 1 per node");
  netns::Mesh::RemoveStale();
  const int subnet = static_cast<int>(getpid() % 400) + 50;
  const int domain = static_cast<int>(getpid() % 100) + 100;
  std::vector<uint32_t> ids;
  for (int i = 0; i < f.nodes; ++i) ids.push_back(static_cast<uint32_t>(i));
  netns::Mesh mesh =
      netns::Mesh::Create("dt" + std::to_string(getpid()), ids, /*with_sim=*/false, subnet);
  const std::string dir =
      (fs::temp_directory_path() / ("meshsense-dt-" + std::to_string(getpid()))).string();
  fs::create_directories(dir);
  for (uint32_t id : ids) {
    auto argv = mesh.Exec(id);
    for (const char* a : {"nft", "-f", "-"}) argv.push_back(a);
    netns::RunChecked(argv, Ruleset(domain));
  }
  Supervisor sup(dir);
  const std::string primary = mesh.node(0).ip, backup = mesh.node(1).ip;
  for (uint32_t id : ids) {
    ProcessSpec p;
    p.name = "node-" + std::to_string(id);
    p.restart = false;
    p.argv = mesh.Exec(id);
    for (const std::string& a :
         {Self(), std::string("discovery-probe"), std::string("--node"), std::to_string(id),
          std::string("--ip"), mesh.node(id).ip, std::string("--participants"),
          std::to_string(f.per_node), std::string("--domain"), std::to_string(domain),
          std::string("--status"), dir + "/status-" + std::to_string(id) + ".json"})
      p.argv.push_back(a);
    if (f.mode == "server") {
      p.argv.insert(p.argv.end(), {"--primary", primary, "--backup", backup});
      if (id <= 1) p.argv.insert(p.argv.end(), {"--server-id", std::to_string(id)});
    } else {
      std::string peers;
      for (uint32_t j : ids) peers += (peers.empty() ? "" : ",") + mesh.node(j).ip;
      p.argv.insert(p.argv.end(), {"--peers", peers});
    }
    sup.Start(p);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto wait_until = [&](double s) {
    while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(s)) {
      sup.Poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // a measurement window
    }
  };
  wait_until(f.startup_s);
  std::map<uint32_t, Bytes> at_startup;
  for (uint32_t id : ids) at_startup[id] = ReadCounters(mesh, id);
  wait_until(f.startup_s + f.steady_s);
  std::map<uint32_t, Bytes> at_end;
  for (uint32_t id : ids) at_end[id] = ReadCounters(mesh, id);
  const int running = static_cast<int>(std::count_if(ids.begin(), ids.end(), [&](uint32_t id) {
    return sup.Running("node-" + std::to_string(id));
  }));
  sup.StopAll();

  json r = {
      {"mode", f.mode},           {"nodes", f.nodes},       {"participants_per_node", f.per_node},
      {"startup_s", f.startup_s}, {"steady_s", f.steady_s}, {"probes_running", running}};
  auto per_min = [](uint64_t b, double s) { return static_cast<double>(b) * 60.0 / s; };
  double su_tx = 0, su_rx = 0, st_tx = 0, st_rx = 0, st_tx_max = 0, data_tx = 0;
  json nodes = json::array();
  int matched = 0, known = 0;
  for (uint32_t id : ids) {
    const Bytes& a = at_startup[id];
    const Bytes& b = at_end[id];
    json n = {{"node", id},
              {"startup_meta_tx_bytes_per_min", per_min(a.meta_tx, f.startup_s)},
              {"startup_meta_rx_bytes_per_min", per_min(a.meta_rx, f.startup_s)},
              {"steady_meta_tx_bytes_per_min", per_min(b.meta_tx - a.meta_tx, f.steady_s)},
              {"steady_meta_rx_bytes_per_min", per_min(b.meta_rx - a.meta_rx, f.steady_s)},
              {"steady_data_tx_bytes_per_min", per_min(b.data_tx - a.data_tx, f.steady_s)}};
    su_tx += n["startup_meta_tx_bytes_per_min"].get<double>();
    su_rx += n["startup_meta_rx_bytes_per_min"].get<double>();
    st_tx += n["steady_meta_tx_bytes_per_min"].get<double>();
    st_rx += n["steady_meta_rx_bytes_per_min"].get<double>();
    data_tx += n["steady_data_tx_bytes_per_min"].get<double>();
    st_tx_max = std::max(st_tx_max, n["steady_meta_tx_bytes_per_min"].get<double>());
    std::ifstream in(dir + "/status-" + std::to_string(id) + ".json");
    const json s = json::parse(in, nullptr, false);
    if (s.is_object()) {
      n["status"] = s;
      for (const auto& m : s["matched"]) matched += m.get<int>();
      for (const auto& k : s["participants"]) known += k.get<int>();
    }
    nodes.push_back(n);
  }
  const double k = static_cast<double>(f.nodes);
  r["per_node"] = nodes;
  r["startup_meta_tx_bytes_per_node_per_min"] = su_tx / k;
  r["startup_meta_rx_bytes_per_node_per_min"] = su_rx / k;
  r["steady_meta_tx_bytes_per_node_per_min"] = st_tx / k;
  r["steady_meta_rx_bytes_per_node_per_min"] = st_rx / k;
  r["steady_meta_tx_bytes_per_min_worst_node"] = st_tx_max;
  r["steady_data_tx_bytes_per_node_per_min"] = data_tx / k;
  // Discovery finished the same either way: every endpoint matched (the sums must agree between
  // the two modes), and how many remote participants each participant was told about.
  r["endpoints_matched"] = matched;
  r["participants_known"] = known;
  fs::remove_all(dir);
  std::printf(
      "discovery %s, %d nodes x %d participants: start-up %.0f B/node/min sent, steady %.0f "
      "B/node/min sent (worst node %.0f), %d endpoint matches, %d participants known\n",
      f.mode.c_str(), f.nodes, f.per_node, su_tx / k, st_tx / k, st_tx_max, matched, known);
  if (!f.out.empty()) std::ofstream(f.out) << r.dump(2) << "\n";
  return running == f.nodes ? 0 : 1;
}

}  // namespace meshsense::mission
