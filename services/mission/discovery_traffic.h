#pragma once
// Discovery traffic on the emulated mesh (docs/deployment.md "Discovery traffic"): `nodes`
// network namespaces on one bridge, perfect links, `per_node` DDS participants in each (one
// process per node, every participant with the endpoints of a typical meshsense service), found by
// unicast initial peers or through two Discovery Servers (node 0 primary, node 1 backup). Each
// node's nftables counters split what it sends and receives into metatraffic (discovery: the
// participants' even unicast ports and the servers' port) and user data; the bytes are reported
// per node per minute for the start-up window and for the steady state after it.

#include <string>
#include <vector>

namespace meshsense::mission {

struct DiscoveryTrafficFlags {
  int nodes = 4;
  int per_node = 4;
  std::string mode = "server";  ///< server | peers
  double startup_s = 30;        ///< the start-up window (from the processes' start)
  double steady_s = 60;         ///< the steady-state window after it
  std::string out;              ///< JSON result file ("": stdout only)
};

/// The measurement (needs root: namespaces). Returns the exit code.
int RunDiscoveryTraffic(const DiscoveryTrafficFlags& flags);

struct DiscoveryProbeFlags {
  int node = 0;
  std::string ip;
  int participants = 4;
  int domain = 0;
  std::vector<std::string> peers;  ///< unicast initial peers (mode peers)
  std::string primary, backup;     ///< the servers' addresses (mode server)
  int server_id = -1;              ///< >= 0: one more participant, that server
  std::string status;              ///< JSON written at SIGTERM: what was discovered and matched
};

/// One node's participants, in its namespace, until SIGTERM.
int RunDiscoveryProbe(const DiscoveryProbeFlags& flags);

}  // namespace meshsense::mission
