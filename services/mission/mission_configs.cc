#include "mission_internal.h"

namespace meshsense::mission {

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

}  // namespace meshsense::mission
