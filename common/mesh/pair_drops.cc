#include "common/mesh/pair_drops.h"

#include <algorithm>

namespace meshsense::mesh {

std::map<std::pair<uint32_t, uint32_t>, double> PairDrops(const std::vector<MeshPosition>& nodes,
                                                          const models::LinkModel& link,
                                                          bool multihop) {
  std::map<std::pair<uint32_t, uint32_t>, double> out;
  const int n = std::min<int>(static_cast<int>(nodes.size()), models::RouteSolver::kMaxNodes);
  std::vector<Eigen::Vector3d> p(n);
  models::RouteSolver::Result r;
  for (int root = 0; root < n; ++root) {
    // RouteSolver routes to node 0: put the root first.
    p[0] = nodes[root].position;
    for (int i = 0, k = 1; i < n; ++i)
      if (i != root) p[k++] = nodes[i].position;
    if (multihop)
      models::RouteSolver::Solve(p.data(), n, link, &r);
    else
      models::RouteSolver::SolveDirect(p.data(), n, link, &r);
    for (int i = 0, k = 1; i < n; ++i) {
      if (i == root) continue;
      out[{nodes[i].node_id, nodes[root].node_id}] = 1.0 - std::clamp(r.beta[k++], 0.0, 1.0);
    }
  }
  return out;
}

}  // namespace meshsense::mesh
