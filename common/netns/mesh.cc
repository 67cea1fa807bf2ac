#include "common/netns/mesh.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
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

}  // namespace

Mesh::Mesh(Mesh&& o) noexcept
    : nodes_(std::move(o.nodes_)), bridge_ns_(std::move(o.bridge_ns_)), owned_(o.owned_) {
  o.owned_ = false;
}

Mesh& Mesh::operator=(Mesh&& o) noexcept {
  if (this != &o) {
    Destroy();
    nodes_ = std::move(o.nodes_);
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
    m.nodes_.push_back(
        {id, tag + "-n" + std::to_string(id), Ip(subnet, 10 + static_cast<int>(id))});
  }
  if (with_sim) m.nodes_.push_back({kSimNode, tag + "-sim", Ip(subnet, 2)});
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
                  "eth0", "netns", n.ns});
      RunChecked({"ip", "-n", m.bridge_ns_, "link", "set", p, "master", "br0"});
      RunChecked({"ip", "-n", m.bridge_ns_, "link", "set", p, "up"});
      RunChecked({"ip", "-n", n.ns, "addr", "add", n.ip + "/24", "dev", "eth0"});
      RunChecked({"ip", "-n", n.ns, "link", "set", "lo", "up"});
      RunChecked({"ip", "-n", n.ns, "link", "set", "eth0", "up"});
      if (n.node_id != kSimNode)
        RunChecked({"ip", "netns", "exec", n.ns, "nft", "-f", "-"},
                   "table inet meshsense {\n  chain input { type filter hook input priority -10; "
                   "policy accept; }\n}\n");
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

void Mesh::WriteRules(const MeshNode& to, const std::map<uint32_t, double>& drop_from) {
  std::ostringstream rules;
  rules << "flush chain inet meshsense input\n";
  for (const auto& from : nodes_) {
    if (from.node_id == to.node_id || from.node_id == kSimNode) continue;
    auto it = drop_from.find(from.node_id);
    const double p = it == drop_from.end() ? 0.0 : std::clamp(it->second, 0.0, 1.0);
    const uint64_t ppm = static_cast<uint64_t>(std::llround(p * kScale));
    if (ppm >= kScale)
      rules << "add rule inet meshsense input ip saddr " << from.ip << " counter drop\n";
    else if (ppm > 0)
      rules << "add rule inet meshsense input ip saddr " << from.ip << " numgen random mod "
            << kScale << " < " << ppm << " counter drop\n";
    rules << "add rule inet meshsense input ip saddr " << from.ip << " counter accept\n";
  }
  RunChecked({"ip", "netns", "exec", to.ns, "nft", "-f", "-"}, rules.str());
}

void Mesh::SetDrops(const std::map<std::pair<uint32_t, uint32_t>, double>& drop) {
  for (const auto& to : nodes_) {
    if (to.node_id == kSimNode) continue;
    std::map<uint32_t, double> from;
    for (const auto& [pair, p] : drop)
      if (pair.second == to.node_id) from[pair.first] = p;
    WriteRules(to, from);
  }
}

void Mesh::Cut(uint32_t id) {
  for (const auto& to : nodes_) {
    if (to.node_id == kSimNode) continue;
    std::map<uint32_t, double> from;
    for (const auto& f : nodes_)
      if (f.node_id != kSimNode && (f.node_id == id || to.node_id == id)) from[f.node_id] = 1.0;
    WriteRules(to, from);
  }
}

Mesh::Counts Mesh::Count(uint32_t from, uint32_t to) const {
  Counts c;
  const std::string src = node(from).ip;
  const std::string out = RunChecked(
      {"ip", "netns", "exec", node(to).ns, "nft", "list", "chain", "inet", "meshsense", "input"});
  std::istringstream in(out);
  std::string line;
  static const std::regex re(R"(counter packets (\d+) bytes \d+ (drop|accept))");
  while (std::getline(in, line)) {
    if (line.find("saddr " + src + " ") == std::string::npos) continue;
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
