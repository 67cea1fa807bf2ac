#include "common/models/link.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshsense::models {

double LinkModel::Beta(double d) const {
  switch (kind) {
    case Kind::kPerfect:
      return 1.0;
    case Kind::kDisc:
      return d <= disc_radius_m ? 1.0 : 0.0;
    case Kind::kErfc:
      break;
  }
  return std::clamp(0.5 * std::erfc((d - center_m) / width_m) - offset, 0.0, 1.0);
}

double LinkModel::MaxRange() const {
  switch (kind) {
    case Kind::kPerfect:
      return std::numeric_limits<double>::infinity();
    case Kind::kDisc:
      return disc_radius_m;
    case Kind::kErfc:
      break;
  }
  if (offset <= 0) return std::numeric_limits<double>::infinity();
  if (offset >= 1) return 0.0;
  // 0.5 erfc(z) = offset  <=>  z = erfcinv(2 offset); bisection (erfc is monotone).
  double lo = -10, hi = 10;
  for (int i = 0; i < 100; ++i) {
    double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(mid) > offset ? lo : hi) = mid;
  }
  return center_m + width_m * 0.5 * (lo + hi);
}

std::vector<int> RouteSolver::Result::Route(int n) const {
  std::vector<int> r;
  if (n < 0 || n >= nodes || (n != 0 && via[n] < 0)) return r;
  for (int cur = n, guard = 0; guard <= nodes; ++guard) {
    r.push_back(cur);
    if (cur == 0) return r;
    cur = via[cur];
    if (cur < 0) return {};
  }
  return {};
}

int RouteSolver::Result::Hops(int n) const {
  auto r = Route(n);
  return r.empty() ? -1 : static_cast<int>(r.size()) - 1;
}

namespace {

// Dense Dijkstra maximising the product of betas (equivalently the shortest path on -log beta).
void Dijkstra(const double* beta, int n, RouteSolver::Result* out) {
  out->nodes = n;
  std::array<bool, RouteSolver::kMaxNodes> done{};
  for (int i = 0; i < n; ++i) {
    out->beta[i] = 0.0;
    out->via[i] = -1;
  }
  out->beta[0] = 1.0;
  for (int iter = 0; iter < n; ++iter) {
    int u = -1;
    double best = 0.0;
    for (int i = 0; i < n; ++i)
      if (!done[i] && out->beta[i] > best) best = out->beta[i], u = i;
    if (u < 0) break;
    done[u] = true;
    const double* row = beta + u * n;
    for (int v = 0; v < n; ++v) {
      if (done[v] || row[v] <= 0.0) continue;
      const double cand = best * row[v];
      if (cand > out->beta[v]) {
        out->beta[v] = cand;
        out->via[v] = u;
      }
    }
  }
}

// A distance beyond which link.Beta is exactly 0 (infinity if there is none), cheap to compute:
// for the erfc fit, 0.5 erfc(z) <= 0.5 exp(-z^2) <= offset once z^2 >= ln(1 / (2 offset)), z >= 0,
// so Beta clamps to 0 there. Lets Solve skip erfc for far pairs; the result is unchanged.
double ZeroBeyond(const LinkModel& link) {
  switch (link.kind) {
    case LinkModel::Kind::kPerfect:
      return std::numeric_limits<double>::infinity();
    case LinkModel::Kind::kDisc:
      return link.disc_radius_m;
    case LinkModel::Kind::kErfc:
      break;
  }
  if (!(link.offset > 0) || !(link.width_m > 0)) return std::numeric_limits<double>::infinity();
  if (link.offset >= 0.5) return link.center_m;
  return link.center_m + link.width_m * std::sqrt(-std::log(2.0 * link.offset));
}

}  // namespace

void RouteSolver::Solve(const Eigen::Vector3d* p, int n, const LinkModel& link, Result* out) {
  n = std::min(n, kMaxNodes);
  double beta[kMaxNodes * kMaxNodes];
  const double cut = ZeroBeyond(link);
  const double cut2 = std::isfinite(cut) ? cut * cut : std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    beta[i * n + i] = 0.0;
    for (int j = i + 1; j < n; ++j) {
      const double d2 = (p[i] - p[j]).squaredNorm();
      const double b = d2 > cut2 ? 0.0 : link.Beta(std::sqrt(d2));
      beta[i * n + j] = b;
      beta[j * n + i] = b;
    }
  }
  Dijkstra(beta, n, out);
}

void RouteSolver::SolveDirect(const Eigen::Vector3d* p, int n, const LinkModel& link, Result* out) {
  n = std::min(n, kMaxNodes);
  out->nodes = n;
  out->beta[0] = 1.0;
  out->via[0] = -1;
  for (int i = 1; i < n; ++i) {
    out->beta[i] = link.Beta((p[i] - p[0]).norm());
    out->via[i] = out->beta[i] > 0 ? 0 : -1;
  }
}

void RouteSolver::SolveMatrix(const double* beta, int n, Result* out) {
  Dijkstra(beta, std::min(n, kMaxNodes), out);
}

}  // namespace meshsense::models
