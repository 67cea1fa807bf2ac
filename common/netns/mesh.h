#pragma once
/// The emulated mesh of a simulated mission (docs/mission.md): every node (ground station,
/// aircraft) and the simulator in a network namespace of its own, joined by a bridge in one more
/// namespace. Packets are forwarded hop by hop: each node forwards IP (ip_forward), has a /32
/// route per destination through its next hop (SetRoutes), and drops what arrives over each link
/// with that link's probability (nftables `numgen random` rules on its interface's ingress hook,
/// keyed by the sending neighbour's MAC address, so a relayed packet is dropped on every hop on
/// its own). Addresses come from 198.18.0.0/15 (RFC 2544 benchmarking space) and exist only
/// inside these namespaces; nothing is routed anywhere else.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace meshsense::netns {

struct MeshNode {
  uint32_t node_id = 0;  ///< mesh node id (0 = ground station); the simulator has id kSimNode
  std::string ns;        ///< namespace name
  std::string ip;        ///< its address on the bridge
  std::string mac;       ///< its interface's MAC address (fixed, so rules can name neighbours)
};

inline constexpr uint32_t kSimNode = 0xffffu;

class Mesh {
 public:
  /// Creates the namespaces and the bridge. `tag` must be short (<= 8 chars) and unique per run;
  /// `subnet` is the third octet of 198.18.<subnet>.0/24 (or 198.19.*) chosen by the caller.
  /// Throws std::runtime_error (and removes what it made) if anything fails.
  static Mesh Create(const std::string& tag, const std::vector<uint32_t>& node_ids, bool with_sim,
                     int subnet);
  /// Re-attaches to an existing mesh (from Describe()) without owning it.
  static Mesh Attach(const std::vector<MeshNode>& nodes);
  Mesh(Mesh&&) noexcept;
  Mesh& operator=(Mesh&&) noexcept;
  Mesh(const Mesh&) = delete;
  ~Mesh();  ///< removes everything if it created it

  const std::vector<MeshNode>& nodes() const { return nodes_; }
  const MeshNode& node(uint32_t node_id) const;
  /// The bridge namespace.
  const std::string& bridge_ns() const { return bridge_ns_; }

  struct Counts {
    uint64_t accepted = 0, dropped = 0;
  };
  /// What crossed the mesh since the previous SetLinkDrops: per link (from, to), the IP packets
  /// `to` received from its neighbour `from` (accepted or dropped there); per pair of nodes
  /// (from, to), the packets `from` itself sent to `to` and those `to` received from `from`
  /// (whatever the route: end to end).
  struct Traffic {
    std::map<std::pair<uint32_t, uint32_t>, Counts> links;
    std::map<std::pair<uint32_t, uint32_t>, uint64_t> sent, received;
  };
  /// Sets the probability that an IP packet sent by neighbour `from` over the link to `to` is lost
  /// there (both node ids; links not listed deliver everything). Applied atomically per receiving
  /// node. Traffic from and to the simulator is never dropped (it stands in for physics, not for
  /// radio). Returns the traffic since the previous call.
  Traffic SetLinkDrops(const std::map<std::pair<uint32_t, uint32_t>, double>& drop);
  /// Routes: next_hop[node][destination] = the neighbour `node` sends packets for `destination` to
  /// (absent, or the destination itself: the direct link). Only changed routes are rewritten.
  void SetRoutes(const std::map<uint32_t, std::map<uint32_t, uint32_t>>& next_hop);
  /// Cuts a node off completely (it receives nothing, so it relays nothing, and nothing it sends
  /// arrives) until the next SetLinkDrops.
  void Cut(uint32_t node_id);
  /// Takes a node's interface down (a network disconnect: its sockets see the network gone, the
  /// kernel drops its routes) or back up (its routes are installed again by the next SetRoutes).
  /// Traffic from the simulator is cut too while it is down.
  void SetLinkUp(uint32_t node_id, bool up);
  /// Packets `to` accepted / dropped from its neighbour `from` since the rules were last written.
  Counts Count(uint32_t from, uint32_t to) const;

  /// argv prefix that runs a program inside a node's namespace.
  std::vector<std::string> Exec(uint32_t node_id) const;
  /// Removes namespaces left behind by runs whose process (pid in the tag) no longer exists.
  static void RemoveStale();

 private:
  Mesh() = default;
  void Destroy();
  /// Rewrites `to`'s link rules; adds the counters read just before to `traffic`.
  void WriteRules(const MeshNode& to, const std::map<uint32_t, double>& drop_from,
                  Traffic* traffic);
  const MeshNode* ByMac(const std::string& mac) const;
  const MeshNode* ByIp(const std::string& ip) const;
  std::vector<MeshNode> nodes_;
  /// Installed routes per node (destination -> next hop), and the end-to-end counters last read.
  std::map<uint32_t, std::map<uint32_t, uint32_t>> routes_;
  std::map<uint32_t, bool> down_;  ///< nodes whose interface SetLinkUp took down
  std::map<std::pair<uint32_t, uint32_t>, uint64_t> sent_total_, received_total_;
  std::string bridge_ns_;
  bool owned_ = false;
};

}  // namespace meshsense::netns
