#include "report_mesh.h"

#include <algorithm>
#include <cmath>

namespace meshsense::mission {

using json = nlohmann::json;

void MeshReport(const ReportInput& in, json* r) {
  struct Agg {
    double time_s = 0, expected = 0;
    uint64_t packets = 0, delivered = 0;
    json route;
  };
  std::map<std::string, Agg> links;                        // "a>b"
  std::map<std::pair<uint32_t, std::string>, Agg> routes;  // (vehicle, "a-b-0")
  std::map<uint32_t, json> hops_series;
  std::map<uint32_t, std::map<int, double>> hops_time;
  std::map<uint32_t, Agg> per_vehicle;
  const auto& log = in.drops;
  auto route_key = [](const json& route) {
    std::string k;
    for (const auto& n : route) k += (k.empty() ? "" : "-") + std::to_string(n.get<uint32_t>());
    return k;
  };
  for (size_t k = 0; k < log.size(); ++k) {
    const json& e = log[k];
    if (!e.contains("hops")) continue;
    const double t0 = e.value("t", 0.0);
    const double t1 = k + 1 < log.size() ? log[k + 1].value("t", 0.0) : in.duration_s;
    const double len = std::max(0.0, std::min(t1, in.duration_s) - std::max(t0, 0.0));
    const bool measured = k + 1 < log.size() && t0 >= 0 && t1 <= in.duration_s;
    const json none = json::object();
    const json& e2e = measured ? log[k + 1].value("e2e", none) : none;
    const json& rx = measured ? log[k + 1].value("rx", none) : none;
    for (const auto& a : in.scenario->aircraft) {
      const std::string v = std::to_string(a.id);
      const int h = e["hops"].value(v, -1);
      const double beta = e["beta"].value(v, 0.0);
      auto& series = hops_series[a.id];
      if (t0 <= in.duration_s && t1 > 0 && (series.empty() || series.back()["hops"] != h))
        series.push_back(
            {{"t", std::max(t0, 0.0)}, {"hops", h}, {"route", e["route"].value(v, json::array())}});
      hops_time[a.id][h] += len;
      Agg& rt = routes[{a.id, route_key(e["route"].value(v, json::array()))}];
      rt.route = e["route"].value(v, json::array());
      rt.time_s += len;
      Agg& pv = per_vehicle[a.id];
      pv.time_s += len;
      pv.expected += beta * len;  // time-weighted truth delivery
      if (e2e.contains(v)) {
        const uint64_t sent = e2e[v][0].get<uint64_t>(), got = e2e[v][1].get<uint64_t>();
        rt.packets += sent;
        rt.delivered += got;
        rt.expected += beta * static_cast<double>(sent);
        pv.packets += sent;
        pv.delivered += got;
      }
    }
    for (const auto& [name, c] : rx.items()) {
      const auto gt = name.find('>');
      if (gt == std::string::npos) continue;
      const uint32_t a = static_cast<uint32_t>(std::stoul(name.substr(0, gt)));
      const uint32_t b = static_cast<uint32_t>(std::stoul(name.substr(gt + 1)));
      const std::string undirected =
          std::to_string(std::min(a, b)) + "-" + std::to_string(std::max(a, b));
      const double beta = e.contains("links") ? e["links"].value(undirected, 0.0) : 0.0;
      const uint64_t acc = c[0].get<uint64_t>(), drop = c[1].get<uint64_t>();
      Agg& l = links[name];
      l.packets += acc + drop;
      l.delivered += acc;
      l.expected += beta * static_cast<double>(acc + drop);
    }
  }
  auto ratio = [](uint64_t num, uint64_t den) -> json {
    if (den == 0) return nullptr;
    return static_cast<double>(num) / static_cast<double>(den);
  };
  // The truth delivery the packets met: their beta, averaged over packets.
  auto per_packet = [](double sum, uint64_t packets) -> json {
    if (packets == 0) return nullptr;
    return sum / static_cast<double>(packets);
  };
  for (auto& jv : (*r)["vehicles"]) {
    const uint32_t id = jv["id"].get<uint32_t>();
    jv["relay_hops"] = hops_series.count(id) ? hops_series[id] : json::array();
    json share = json::object();
    int max_hops = 0;
    for (const auto& [h, s] : hops_time[id]) {
      share[std::to_string(h)] = s;
      if (s > 0) max_hops = std::max(max_hops, h);
    }
    jv["relay_hops_time_s"] = share;
    jv["relay_hops_max"] = max_hops;
    const Agg& pv = per_vehicle[id];
    jv["route_delivery"] = {{"truth_mean", pv.time_s > 0 ? json(pv.expected / pv.time_s) : json()},
                            {"packets_sent", pv.packets},
                            {"packets_received", pv.delivered},
                            {"measured", ratio(pv.delivered, pv.packets)}};
  }
  json jl = json::array();
  for (const auto& [name, l] : links) {
    const auto gt = name.find('>');
    jl.push_back({{"from", std::stoul(name.substr(0, gt))},
                  {"to", std::stoul(name.substr(gt + 1))},
                  {"packets", l.packets},
                  {"delivered", l.delivered},
                  {"measured_delivery", ratio(l.delivered, l.packets)},
                  {"expected_delivery", per_packet(l.expected, l.packets)}});
  }
  (*r)["links"] = jl;
  json jr = json::array();
  for (const auto& [key, rt] : routes) {
    if (rt.time_s <= 0) continue;
    jr.push_back({{"vehicle", key.first},
                  {"route", rt.route},
                  {"hops", static_cast<int>(rt.route.size()) - 1},
                  {"time_s", rt.time_s},
                  {"packets_sent", rt.packets},
                  {"packets_received", rt.delivered},
                  {"measured_delivery", ratio(rt.delivered, rt.packets)},
                  {"expected_delivery", per_packet(rt.expected, rt.packets)}});
  }
  (*r)["routes"] = jr;
  (*r)["mesh_routing"] = {
      {"forwarding", in.mesh == "netns" ? "hop-by-hop" : "none"},
      {"route_changes", log.empty() ? 0 : log.back().value("route_changes", uint64_t{0})}};
}

}  // namespace meshsense::mission
