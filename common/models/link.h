#pragma once
/// Packet erasure link models (thesis eq. 2.13, 3.10) and the best-route delivery probability over
/// a multi-hop mesh (eq. 2.15-2.18, 6.5).

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace meshsense::models {

/// beta(d) = clamp(0.5 erfc((d - center) / width) - offset, 0, 1), or the disc model
/// beta = 1 for d <= disc_radius, else 0.
struct LinkModel {
  enum class Kind { kErfc, kDisc, kPerfect };
  Kind kind = Kind::kErfc;
  double center_m = 461.0;
  double width_m = 195.0;
  double offset = 0.085;
  double disc_radius_m = 0.0;

  static LinkModel Thesis() { return {}; }
  static LinkModel Disc(double r0) { return {Kind::kDisc, 0, 1, 0, r0}; }
  static LinkModel Perfect() { return {Kind::kPerfect, 0, 1, 0, 0}; }
  static LinkModel Erfc(double center, double width, double offset) {
    return {Kind::kErfc, center, width, offset, 0};
  }

  /// Delivery probability of one hop over distance d [m].
  double Beta(double d) const;
  /// The distance beyond which Beta is 0 (infinity for kPerfect).
  double MaxRange() const;
};

/// Best routes to the base (node 0) on a graph of link probabilities: a shortest path on
/// -log(beta), no edge where beta = 0. Fixed capacity so the planner's inner loop never allocates.
class RouteSolver {
 public:
  static constexpr int kMaxNodes = 32;

  /// beta[n] for every node n (beta[0] = 1), and via[n] = next hop towards the base (-1: none).
  struct Result {
    int nodes = 0;
    std::array<double, kMaxNodes> beta{};
    std::array<int, kMaxNodes> via{};
    /// The route from node n to the base: n, next hop, ..., 0 (empty when unreachable).
    std::vector<int> Route(int n) const;
    /// Hops on n's best route (0 for the base, -1 when unreachable).
    int Hops(int n) const;
  };

  /// positions[0] is the base; links from the model, all pairs allowed.
  static void Solve(const Eigen::Vector3d* positions, int nodes, const LinkModel& link,
                    Result* out);
  /// Direct only: beta[n] = link(|p_n - p_0|), via[n] = 0.
  static void SolveDirect(const Eigen::Vector3d* positions, int nodes, const LinkModel& link,
                          Result* out);
  /// From a symmetric matrix of link probabilities (row/col 0 = base).
  static void SolveMatrix(const double* beta_row_major, int nodes, Result* out);
};

}  // namespace meshsense::models
