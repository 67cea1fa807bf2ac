#pragma once
/// Per-pair packet drop probabilities of the emulated mesh: for every ordered pair of nodes,
/// 1 - beta of the best route between them (multi-hop: through any other node, as the mesh's
/// routing protocol would choose, eq. 2.17-2.18; direct: the one link). Links are symmetric and
/// independent, as in the thesis's model.

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/models/link.h"

namespace meshsense::mesh {

struct MeshPosition {
  uint32_t node_id;
  Eigen::Vector3d position;
};

/// drop[(from, to)] for every ordered pair of distinct nodes.
std::map<std::pair<uint32_t, uint32_t>, double> PairDrops(const std::vector<MeshPosition>& nodes,
                                                          const models::LinkModel& link,
                                                          bool multihop);

}  // namespace meshsense::mesh
