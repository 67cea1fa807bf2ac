#pragma once
/// Routing of the emulated mesh (docs/mission.md): per-link delivery probabilities from the truth
/// positions and the link model (thesis eq. 2.13), and, for every node and destination, the next
/// hop chosen like B.A.T.M.A.N.: the neighbour through which the route to the destination delivers
/// best (the product of its links' betas, eq. 2.17-2.18, times an optional per-hop penalty), with
/// hysteresis so that routes do not flap between near-equal choices. Pure math: the launcher
/// installs the next hops as IP routes and the per-link drops as packet filters.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/models/link.h"

namespace meshsense::mesh {

struct MeshPosition {
  uint32_t node_id;
  Eigen::Vector3d position;
};

/// Symmetric link delivery probabilities between the nodes, in their order (diagonal 0).
Eigen::MatrixXd LinkBetas(const std::vector<MeshPosition>& nodes, const models::LinkModel& link);

struct RouterOptions {
  bool multihop = true;  ///< false: every route is the direct link (no relaying)
  /// A node keeps its next hop towards a destination while the route through it delivers at least
  /// (1 - hysteresis) of the best route's delivery (and more than 0).
  double hysteresis = 0.1;
  /// Each hop multiplies a route's quality by (1 - hop_penalty) when routes are compared, as
  /// batman-adv's hop_penalty does (30/255 there); 0 compares the thesis's product of betas.
  double hop_penalty = 0.0;
};

class MeshRouter {
 public:
  /// At most models::RouteSolver::kMaxNodes nodes.
  explicit MeshRouter(std::vector<uint32_t> node_ids, RouterOptions options = {});

  /// New link qualities (LinkBetas's order and size). Returns how many (node, destination) next
  /// hops changed (all of them count on the first update).
  int Update(const Eigen::MatrixXd& beta);

  /// The next hop from `from` towards `to` (== `to`: the direct link).
  uint32_t NextHop(uint32_t from, uint32_t to) const;
  /// The route: from, relays..., to.
  std::vector<uint32_t> Route(uint32_t from, uint32_t to) const;
  /// Hops on Route() (1: direct).
  int Hops(uint32_t from, uint32_t to) const {
    return static_cast<int>(Route(from, to).size()) - 1;
  }
  /// Delivery probability of Route() at the last update: the product of its links' betas.
  double RouteDelivery(uint32_t from, uint32_t to) const;
  /// Next-hop changes over every update after the first.
  uint64_t changes() const { return changes_; }
  const std::vector<uint32_t>& nodes() const { return ids_; }

 private:
  int Index(uint32_t id) const;
  std::vector<int> IndexRoute(int from, int to) const;
  std::vector<uint32_t> ids_;
  RouterOptions options_;
  Eigen::MatrixXd beta_;
  std::vector<std::vector<int>> next_;  ///< next_[from][to], node indices
  bool initialised_ = false;
  uint64_t changes_ = 0;
};

}  // namespace meshsense::mesh
