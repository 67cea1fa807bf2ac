// The batch smoother's first guesses: a grid search over the measurements' area for starts that
// the solver then refines (docs/estimation.md "Batch smoother").
#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/LU>

#include "common/estimation/batch.h"

namespace meshsense::estimation {

namespace {
constexpr double kInvLn10 = 0.434294481903251827651;
constexpr double kMinR2 = models::kMinRangeM * models::kMinRangeM;
}  // namespace

std::vector<Vec4> BatchSmoother::GridStarts(int starts) const {
  std::vector<Vec4> out;
  const size_t n = sx_.size();
  if (n == 0 || starts <= 0 || !(options_.search_spacing_m > 0)) return out;
  const size_t stride = std::max<size_t>(1, n / std::max(1, options_.search_max_measurements));
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < n; ++i) c += Eigen::Vector2d(sx_[i], sy_[i]);
  c /= static_cast<double>(n);
  // Prior on (kappa, alpha) and on position, as information (the conditional form is not needed
  // for a coarse search; the thesis P0 is diagonal).
  Eigen::Matrix2d lr = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d lp = Eigen::Matrix2d::Zero();
  if (options_.use_prior) {
    const Mat4 info = prior_cov_.inverse();
    lp = info.topLeftCorner<2, 2>();
    lr = info.bottomRightCorner<2, 2>();
  }
  const Eigen::Vector2d mr = prior_mean_.tail<2>();
  const Eigen::Vector2d mp = prior_mean_.head<2>();
  const double scale = static_cast<double>(stride);
  struct Cell {
    Eigen::Vector2d p;
    Eigen::Vector2d theta;
    double cost;
  };
  std::vector<Cell> cells;
  const double sp = options_.search_spacing_m, r0 = options_.search_radius_m;
  const double dy = sp * std::sqrt(3.0) / 2.0;
  const int rows = static_cast<int>(std::floor(r0 / dy));
  const int cols = static_cast<int>(std::floor(r0 / sp)) + 1;
  for (int i = -rows; i <= rows; ++i) {
    for (int j = -cols; j <= cols; ++j) {
      const Eigen::Vector2d off(j * sp + ((i & 1) ? 0.5 * sp : 0.0), i * dy);
      if (off.norm() > r0) continue;
      const Eigen::Vector2d p = c + off;
      // h = kappa - 10 alpha l: linear in theta = (kappa, alpha) with row g = [1, -10 l].
      Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
      Eigen::Vector2d b = Eigen::Vector2d::Zero();
      double zz = 0;
      for (size_t k = 0; k < n; k += stride) {
        const double dx = p[0] - sx_[k], dyy = p[1] - sy_[k];
        const double r2 = std::max(kMinR2, dx * dx + dyy * dyy + sz_[k] * sz_[k]);
        const double l = 0.5 * kInvLn10 * std::log(r2);
        const double w2 = w_[k] * w_[k];
        const Eigen::Vector2d g(1.0, -10.0 * l);
        a.noalias() += w2 * g * g.transpose();
        b += w2 * z_[k] * g;
        zz += w2 * z_[k] * z_[k];
      }
      a *= scale;
      b *= scale;
      zz *= scale;
      const Eigen::Matrix2d h = a + lr;
      const double det = h(0, 0) * h(1, 1) - h(0, 1) * h(1, 0);
      if (!(det > 0)) continue;
      const Eigen::Vector2d rhs = b + lr * mr;
      Eigen::Vector2d th(h(1, 1) * rhs[0] - h(0, 1) * rhs[1], h(0, 0) * rhs[1] - h(1, 0) * rhs[0]);
      th /= det;
      th[1] = std::clamp(th[1], options_.alpha_min, options_.alpha_max);
      const Eigen::Vector2d dr = th - mr, dp = p - mp;
      const double cost = zz - 2.0 * th.dot(b) + th.dot(a * th) + dr.dot(lr * dr) + dp.dot(lp * dp);
      cells.push_back(Cell{p, th, cost});
    }
  }
  std::sort(cells.begin(), cells.end(),
            [](const Cell& x, const Cell& y) { return x.cost < y.cost; });
  // The best cells, at least 4 grid spacings apart.
  const double sep2 = 16.0 * sp * sp;
  for (const Cell& cell : cells) {
    bool far = true;
    for (const Vec4& o : out) far = far && (o.head<2>() - cell.p).squaredNorm() > sep2;
    if (!far) continue;
    out.push_back(Vec4(cell.p[0], cell.p[1], cell.theta[0], cell.theta[1]));
    if (static_cast<int>(out.size()) >= starts) break;
  }
  return out;
}

}  // namespace meshsense::estimation
