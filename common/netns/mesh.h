#pragma once
/// The emulated mesh of a simulated mission: every node (ground station, aircraft) and the
/// simulator in a network namespace of its own, joined by a bridge in one more namespace, with
/// per-pair packet drops applied by nftables `numgen random` rules on each node's input hook.
/// Addresses come from 198.18.0.0/15 (RFC 2544 benchmarking space) and exist only inside these
/// namespaces; nothing is routed anywhere else.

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

  /// Sets drop probabilities for packets from `from` arriving at `to` (both node ids; pairs not
  /// listed are delivered). Applied atomically per receiving node. Traffic from and to the
  /// simulator is never dropped (it stands in for physics, not for radio).
  void SetDrops(const std::map<std::pair<uint32_t, uint32_t>, double>& drop);
  /// Cuts a node off completely (every packet to and from it is dropped) until SetDrops or Restore.
  void Cut(uint32_t node_id);
  /// Packets from `from` that `to` accepted / dropped since the rules were last written.
  struct Counts {
    uint64_t accepted = 0, dropped = 0;
  };
  Counts Count(uint32_t from, uint32_t to) const;

  /// argv prefix that runs a program inside a node's namespace.
  std::vector<std::string> Exec(uint32_t node_id) const;
  /// Removes namespaces left behind by runs whose process (pid in the tag) no longer exists.
  static void RemoveStale();

 private:
  Mesh() = default;
  void Destroy();
  void WriteRules(const MeshNode& to, const std::map<uint32_t, double>& drop_from);
  std::vector<MeshNode> nodes_;
  std::string bridge_ns_;
  bool owned_ = false;
};

}  // namespace meshsense::netns
