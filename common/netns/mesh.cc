#include "common/netns/mesh.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "common/netns/command.h"

namespace meshsense::netns {

namespace {

constexpr uint64_t kScale = 1'000'000;  // drop probabilities in parts per million

std::string Ip(int subnet, int host) {
  return "198." + std::to_string(18 + subnet / 256) + "." + std::to_string(subnet % 256) + "." +
         std::to_string(host);
}

// Locally administered, unique per node on its bridge (host part of its address in the last two
// octets).
std::string Mac(int host) {
  char b[18];
  std::snprintf(b, sizeof(b), "02:4d:53:00:%02x:%02x", (host >> 8) & 0xff, host & 0xff);
  return b;
}

// A node forwards (it is a relay), takes no ICMP redirects and sends none (on a shared segment
// the kernel would otherwise tell the sender to skip the relay), and filters no reverse paths.
const char* const kRouterSysctls[] = {
    "net.ipv4.ip_forward=1",
    "net.ipv4.conf.all.send_redirects=0",
    "net.ipv4.conf.default.send_redirects=0",
    "net.ipv4.conf.eth0.send_redirects=0",
    "net.ipv4.conf.all.accept_redirects=0",
    "net.ipv4.conf.default.accept_redirects=0",
    "net.ipv4.conf.eth0.accept_redirects=0",
    "net.ipv4.conf.all.rp_filter=0",
    "net.ipv4.conf.eth0.rp_filter=0",
};

}  // namespace

Mesh::Mesh(Mesh&& o) noexcept
    : nodes_(std::move(o.nodes_)),
      routes_(std::move(o.routes_)),
      down_(std::move(o.down_)),
      sent_total_(std::move(o.sent_total_)),
      received_total_(std::move(o.received_total_)),
      bridge_ns_(std::move(o.bridge_ns_)),
      owned_(o.owned_) {
  o.owned_ = false;
}

Mesh& Mesh::operator=(Mesh&& o) noexcept {
  if (this != &o) {
    Destroy();
    nodes_ = std::move(o.nodes_);
    routes_ = std::move(o.routes_);
    down_ = std::move(o.down_);
    sent_total_ = std::move(o.sent_total_);
    received_total_ = std::move(o.received_total_);
    bridge_ns_ = std::move(o.bridge_ns_);
    owned_ = o.owned_;
    o.owned_ = false;
  }
  return *this;
}

Mesh::~Mesh() { Destroy(); }

void Mesh::Destroy() {
  if (!owned_) return;
  for (const auto& n : nodes_) RunCommand({"ip", "netns", "del", n.ns});
  if (!bridge_ns_.empty()) RunCommand({"ip", "netns", "del", bridge_ns_});
  owned_ = false;
}

Mesh Mesh::Create(const std::string& tag, const std::vector<uint32_t>& node_ids, bool with_sim,
                  int subnet) {
  if (subnet < 0 || subnet >= 512) throw std::invalid_argument("mesh subnet must be in [0, 512)");
  Mesh m;
  m.owned_ = true;
  m.bridge_ns_ = tag + "-br";
  for (uint32_t id : node_ids) {
    if (id > 200) throw std::invalid_argument("mesh node ids must be <= 200");
    const int host = 10 + static_cast<int>(id);
    m.nodes_.push_back({id, tag + "-n" + std::to_string(id), Ip(subnet, host), Mac(host)});
  }
  if (with_sim) m.nodes_.push_back({kSimNode, tag + "-sim", Ip(subnet, 2), Mac(2)});
  try {
    RunChecked({"ip", "netns", "add", m.bridge_ns_});
    RunChecked({"ip", "-n", m.bridge_ns_, "link", "add", "br0", "type", "bridge"});
    RunChecked({"ip", "-n", m.bridge_ns_, "link", "set", "br0", "up"});
    int port = 0;
    for (const auto& n : m.nodes_) {
      RunChecked({"ip", "netns", "add", n.ns});
      RunChecked(
          {"ip", "netns", "exec", n.ns, "sysctl", "-qw", "net.ipv6.conf.all.disable_ipv6=1"});
      RunChecked(
          {"ip", "netns", "exec", n.ns, "sysctl", "-qw", "net.ipv6.conf.default.disable_ipv6=1"});
      const std::string p = "p" + std::to_string(port++);
      RunChecked({"ip", "-n", m.bridge_ns_, "link", "add", p, "type", "veth", "peer", "name",
                  "eth0", "address", n.mac, "netns", n.ns});
      RunChecked({"ip", "-n", m.bridge_ns_, "link", "set", p, "master", "br0"});
      RunChecked({"ip", "-n", m.bridge_ns_, "link", "set", p, "up"});
      RunChecked({"ip", "-n", n.ns, "addr", "add", n.ip + "/24", "dev", "eth0"});
      RunChecked({"ip", "-n", n.ns, "link", "set", "lo", "up"});
      RunChecked({"ip", "-n", n.ns, "link", "set", "eth0", "up"});
      if (n.node_id == kSimNode) continue;
      std::vector<std::string> sysctl = {"ip", "netns", "exec", n.ns, "sysctl", "-qw"};
      sysctl.insert(sysctl.end(), std::begin(kRouterSysctls), std::end(kRouterSysctls));
      RunChecked(sysctl);
      // Link drops on the interface's ingress (before routing, so forwarded packets meet them as
      // much as those for the node itself); end-to-end counters on the node's own input and
      // output.
      std::ostringstream t;
      t << "table netdev meshsense {\n  chain ingress { type filter hook ingress device eth0 "
           "priority -10; policy accept; }\n}\n"
        << "table inet meshsense_e2e {\n  chain output { type filter hook output priority 0; "
           "policy accept;\n";
      for (const auto& o : m.nodes_)
        if (o.node_id != n.node_id && o.node_id != kSimNode)
          t << "    ip daddr " << o.ip << " counter\n";
      t << "  }\n  chain input { type filter hook input priority 0; policy accept;\n";
      for (const auto& o : m.nodes_)
        if (o.node_id != n.node_id && o.node_id != kSimNode)
          t << "    ip saddr " << o.ip << " counter\n";
      t << "  }\n}\n";
      RunChecked({"ip", "netns", "exec", n.ns, "nft", "-f", "-"}, t.str());
    }
    // Fixed neighbour entries: no ARP, whose loss would otherwise stand in for the radio's.
    for (const auto& n : m.nodes_) {
      std::ostringstream neigh;
      for (const auto& o : m.nodes_)
        if (o.node_id != n.node_id)
          neigh << "neigh replace " << o.ip << " lladdr " << o.mac << " dev eth0 nud permanent\n";
      RunChecked({"ip", "-n", n.ns, "-batch", "-"}, neigh.str());
    }
  } catch (...) {
    m.Destroy();
    throw;
  }
  return m;
}

Mesh Mesh::Attach(const std::vector<MeshNode>& nodes) {
  Mesh m;
  m.nodes_ = nodes;
  return m;
}

const MeshNode& Mesh::node(uint32_t id) const {
  for (const auto& n : nodes_)
    if (n.node_id == id) return n;
  throw std::out_of_range("no mesh node " + std::to_string(id));
}

std::vector<std::string> Mesh::Exec(uint32_t id) const {
  return {"ip", "netns", "exec", node(id).ns};
}

const MeshNode* Mesh::ByMac(const std::string& mac) const {
  for (const auto& n : nodes_)
    if (n.mac == mac) return &n;
  return nullptr;
}

const MeshNode* Mesh::ByIp(const std::string& ip) const {
  for (const auto& n : nodes_)
    if (n.ip == ip) return &n;
  return nullptr;
}

void Mesh::WriteRules(const MeshNode& to, const std::map<uint32_t, double>& drop_from,
                      Traffic* traffic) {
  // One nft run: read the counters, then replace the link rules (which resets theirs).
  std::ostringstream rules;
  rules << "list table netdev meshsense\nlist table inet meshsense_e2e\n"
        << "flush chain netdev meshsense ingress\n";
  for (const auto& from : nodes_) {
    if (from.node_id == to.node_id || from.node_id == kSimNode) continue;
    auto it = drop_from.find(from.node_id);
    const double p = it == drop_from.end() ? 0.0 : std::clamp(it->second, 0.0, 1.0);
    const uint64_t ppm = static_cast<uint64_t>(std::llround(p * kScale));
    const std::string match = "add rule netdev meshsense ingress ether saddr " + from.mac +
                              " ether daddr " + to.mac + " ether type ip ";
    if (ppm >= kScale)
      rules << match << "counter drop\n";
    else if (ppm > 0)
      rules << match << "numgen random mod " << kScale << " < " << ppm << " counter drop\n";
    rules << match << "counter accept\n";
  }
  const std::string out = RunChecked({"ip", "netns", "exec", to.ns, "nft", "-f", "-"}, rules.str());
  if (!traffic) return;
  static const std::regex link_re(
      R"(ether saddr ([0-9a-f:]{17}) .*counter packets (\d+) bytes \d+ (drop|accept))");
  static const std::regex e2e_re(R"(ip (saddr|daddr) ([0-9.]+) counter packets (\d+))");
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, link_re)) {
      const MeshNode* from = ByMac(m[1]);
      if (!from) continue;
      Counts& c = traffic->links[{from->node_id, to.node_id}];
      (m[3] == "drop" ? c.dropped : c.accepted) += std::stoull(m[2]);
    } else if (std::regex_search(line, m, e2e_re)) {
      const MeshNode* other = ByIp(m[2]);
      if (!other) continue;
      const bool out_chain = m[1] == "daddr";  // output: sent by `to` to `other`
      const std::pair<uint32_t, uint32_t> key = out_chain
                                                    ? std::make_pair(to.node_id, other->node_id)
                                                    : std::make_pair(other->node_id, to.node_id);
      auto& total = out_chain ? sent_total_[key] : received_total_[key];
      const uint64_t now = std::stoull(m[3]);
      (out_chain ? traffic->sent : traffic->received)[key] = now >= total ? now - total : now;
      total = now;
    }
  }
}

Mesh::Traffic Mesh::SetLinkDrops(const std::map<std::pair<uint32_t, uint32_t>, double>& drop) {
  Traffic traffic;
  for (const auto& to : nodes_) {
    if (to.node_id == kSimNode) continue;
    std::map<uint32_t, double> from;
    for (const auto& [pair, p] : drop)
      if (pair.second == to.node_id) from[pair.first] = p;
    WriteRules(to, from, &traffic);
  }
  return traffic;
}

void Mesh::SetRoutes(const std::map<uint32_t, std::map<uint32_t, uint32_t>>& next_hop) {
  for (const auto& n : nodes_) {
    if (n.node_id == kSimNode || down_[n.node_id]) continue;
    std::map<uint32_t, uint32_t> want;
    if (auto it = next_hop.find(n.node_id); it != next_hop.end())
      for (const auto& [dst, via] : it->second)
        if (dst != via && dst != n.node_id && dst != kSimNode) want[dst] = via;
    auto& have = routes_[n.node_id];
    std::ostringstream batch;
    for (const auto& [dst, via] : want) {
      auto h = have.find(dst);
      if (h == have.end() || h->second != via)
        batch << "route replace " << node(dst).ip << "/32 via " << node(via).ip << " dev eth0\n";
    }
    for (const auto& [dst, via] : have)
      if (!want.count(dst)) batch << "route del " << node(dst).ip << "/32\n";
    if (batch.str().empty()) continue;
    RunChecked({"ip", "-n", n.ns, "-batch", "-"}, batch.str());
    have = want;
  }
}

void Mesh::Cut(uint32_t id) {
  for (const auto& to : nodes_) {
    if (to.node_id == kSimNode) continue;
    std::map<uint32_t, double> from;
    for (const auto& f : nodes_)
      if (f.node_id != kSimNode && (f.node_id == id || to.node_id == id)) from[f.node_id] = 1.0;
    WriteRules(to, from, nullptr);
  }
}

void Mesh::SetLinkUp(uint32_t id, bool up) {
  RunChecked({"ip", "-n", node(id).ns, "link", "set", "dev", "eth0", up ? "up" : "down"});
  down_[id] = !up;
  // Down, the kernel removed the node's routes through eth0; up, SetRoutes writes them all again.
  routes_[id].clear();
}

Mesh::Counts Mesh::Count(uint32_t from, uint32_t to) const {
  Counts c;
  const std::string src = node(from).mac;
  const std::string out = RunChecked({"ip", "netns", "exec", node(to).ns, "nft", "list", "chain",
                                      "netdev", "meshsense", "ingress"});
  std::istringstream in(out);
  std::string line;
  static const std::regex re(R"(counter packets (\d+) bytes \d+ (drop|accept))");
  while (std::getline(in, line)) {
    if (line.find("ether saddr " + src + " ") == std::string::npos) continue;
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    (m[2] == "drop" ? c.dropped : c.accepted) += std::stoull(m[1]);
  }
  return c;
}

void Mesh::RemoveStale() {
  const std::string list = RunCommand({"ip", "netns", "list"}).output;
  std::istringstream in(list);
  std::string line;
  static const std::regex re(R"(^(ms(\d+))-(br|sim|n\d+)\b)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(m[2]));
    if (kill(pid, 0) == 0 || errno == EPERM) continue;
    RunCommand({"ip", "netns", "del", line.substr(0, line.find(' '))});
  }
}

}  // namespace meshsense::netns
