#include "common/mesh/routing.h"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace meshsense::mesh {

Eigen::MatrixXd LinkBetas(const std::vector<MeshPosition>& nodes, const models::LinkModel& link) {
  const int n = static_cast<int>(nodes.size());
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      b(i, j) = b(j, i) =
          std::clamp(link.Beta((nodes[i].position - nodes[j].position).norm()), 0.0, 1.0);
  return b;
}

MeshRouter::MeshRouter(std::vector<uint32_t> node_ids, RouterOptions options)
    : ids_(std::move(node_ids)), options_(options) {
  const int n = static_cast<int>(ids_.size());
  if (n > models::RouteSolver::kMaxNodes)
    throw std::invalid_argument("MeshRouter: at most " +
                                std::to_string(models::RouteSolver::kMaxNodes) + " nodes");
  beta_ = Eigen::MatrixXd::Zero(n, n);
  next_.assign(n, std::vector<int>(n, 0));
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < n; ++d) next_[i][d] = d;
}

int MeshRouter::Index(uint32_t id) const {
  for (size_t i = 0; i < ids_.size(); ++i)
    if (ids_[i] == id) return static_cast<int>(i);
  throw std::out_of_range("MeshRouter: no node " + std::to_string(id));
}

int MeshRouter::Update(const Eigen::MatrixXd& beta) {
  const int n = static_cast<int>(ids_.size());
  if (beta.rows() != n || beta.cols() != n)
    throw std::invalid_argument("MeshRouter::Update: link matrix of the wrong size");
  beta_ = beta;
  int changed = 0;
  if (!options_.multihop) {
    const bool first = !initialised_;
    initialised_ = true;
    return first ? n * (n - 1) : 0;
  }
  // Route quality used for choosing: beta per link times (1 - hop_penalty) per hop.
  const double keep = std::clamp(1.0 - options_.hop_penalty, 0.0, 1.0);
  std::array<double, models::RouteSolver::kMaxNodes * models::RouteSolver::kMaxNodes> w{};
  std::array<int, models::RouteSolver::kMaxNodes> order{};  // solver index -> node index
  models::RouteSolver::Result best;
  for (int d = 0; d < n; ++d) {
    // RouteSolver routes to its node 0: put the destination first.
    order[0] = d;
    for (int i = 0, k = 1; i < n; ++i)
      if (i != d) order[k++] = i;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) w[a * n + b] = a == b ? 0.0 : beta(order[a], order[b]) * keep;
    models::RouteSolver::SolveMatrix(w.data(), n, &best);
    std::vector<double> q(n, 0.0);  // best quality from each node to d
    std::vector<int> via(n, d);     // its next hop on the best route (d when unreachable)
    for (int k = 0; k < n; ++k) {
      q[order[k]] = best.beta[k];
      if (k > 0 && best.via[k] >= 0) via[order[k]] = order[best.via[k]];
    }
    std::vector<int> next(n, d);
    for (int i = 0; i < n; ++i) {
      if (i == d) continue;
      const int cur = next_[i][d];
      const double cur_q = cur == d ? beta(i, d) * keep : beta(i, cur) * keep * q[cur];
      const bool hold = initialised_ && cur_q > 0 && cur_q >= (1.0 - options_.hysteresis) * q[i];
      next[i] = hold ? cur : via[i];
    }
    // Holding some old next hops while others moved may close a loop: then take the best tree,
    // which has none.
    for (int i = 0; i < n; ++i) {
      int at = i, steps = 0;
      while (at != d && steps <= n) at = next[at], ++steps;
      if (at != d) {
        next = via;
        break;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (i == d || next_[i][d] == next[i]) continue;
      next_[i][d] = next[i];
      ++changed;
    }
  }
  if (initialised_) changes_ += static_cast<uint64_t>(changed);
  const bool first = !initialised_;
  initialised_ = true;
  return first ? n * (n - 1) : changed;
}

std::vector<int> MeshRouter::IndexRoute(int from, int to) const {
  std::vector<int> r = {from};
  const int n = static_cast<int>(ids_.size());
  for (int at = from; at != to && static_cast<int>(r.size()) <= n;) {
    at = options_.multihop ? next_[at][to] : to;
    r.push_back(at);
  }
  return r;
}

uint32_t MeshRouter::NextHop(uint32_t from, uint32_t to) const {
  const int f = Index(from), t = Index(to);
  return ids_[options_.multihop && f != t ? next_[f][t] : t];
}

std::vector<uint32_t> MeshRouter::Route(uint32_t from, uint32_t to) const {
  std::vector<uint32_t> out;
  for (int i : IndexRoute(Index(from), Index(to))) out.push_back(ids_[i]);
  return out;
}

double MeshRouter::RouteDelivery(uint32_t from, uint32_t to) const {
  const auto r = IndexRoute(Index(from), Index(to));
  double p = 1.0;
  for (size_t k = 1; k < r.size(); ++k) p *= beta_(r[k - 1], r[k]);
  return p;
}

}  // namespace meshsense::mesh
