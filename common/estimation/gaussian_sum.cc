#include "common/estimation/gaussian_sum.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "common/models/rssi.h"

namespace meshsense::estimation {

namespace {
constexpr double kLog2Pi = 1.83787706640934548356;
}

RssiGaussianSumUkf::RssiGaussianSumUkf(const RssiTuning& tuning, const UkfParams& params,
                                       const GaussianSumOptions& options)
    : RssiEstimator(tuning), params_(params), options_(options) {
  options_.max_components = std::max(1, options_.max_components);
  weights_ok_ = UnscentedWeights::For(4, params_, &w4_) && UnscentedWeights::For(2, params_, &w2_);
  comp_.reserve(options_.max_components);
  next_.reserve(options_.max_components);
}

Status RssiGaussianSumUkf::DoReset(const Vec4& mean, const Mat4& cov) {
  if (!weights_ok_) return Status::kInvalidInput;
  comp_.clear();
  Mat4 p = 0.5 * (cov + cov.transpose());
  if (options_.fix_radio) {
    p.bottomRightCorner<2, 2>().setZero();
    p.topRightCorner<2, 2>().setZero();
    p.bottomLeftCorner<2, 2>().setZero();
  }
  comp_.push_back(Component{mean, p, 0.0});
  since_merge_ = 0;
  ComputeMoments();
  return Status::kOk;
}

Status RssiGaussianSumUkf::InitializeDisc(const Vec3& sensor, const Eigen::Vector2d& radio_mean,
                                          const Eigen::Matrix2d& radio_cov, const Area* area) {
  if (!weights_ok_ || !ValidRssiInput(0.0, sensor) || !radio_mean.allFinite() ||
      !radio_cov.allFinite() || !(options_.spacing_m > 0) || !(options_.listen_radius_m > 0) ||
      (area && (!area->mean.allFinite() || !(area->sigma_m > 0)))) {
    return Record(Status::kInvalidInput);
  }
  Eigen::Matrix2d rc = 0.5 * (radio_cov + radio_cov.transpose());
  if (!options_.fix_radio && !SymmetrizeAndCheck<2>(&rc)) return Record(Status::kInvalidInput);
  std::vector<Eigen::Vector2d> centres;
  const double s = HexGrid(options_.spacing_m, options_.listen_radius_m, &centres);
  const double sd = options_.sigma_fraction * s;
  Mat4 p = Mat4::Zero();
  p(0, 0) = p(1, 1) = sd * sd;
  if (!options_.fix_radio) p.bottomRightCorner<2, 2>() = rc;
  comp_.clear();
  // The area's density at a component is that of N(area mean, (sigma^2 + sd^2) I) at its centre:
  // the search prior convolved with the component's own spread.
  const double v = area ? area->sigma_m * area->sigma_m + sd * sd : 1.0;
  for (const auto& c : centres) {
    const Eigen::Vector2d at(sensor[0] + c[0], sensor[1] + c[1]);
    const double logw = area ? -0.5 * (at - area->mean).squaredNorm() / v : 0.0;
    comp_.push_back(Component{Vec4(at[0], at[1], radio_mean[0], radio_mean[1]), p, logw});
  }
  Normalize(&comp_);
  since_merge_ = 0;
  ComputeMoments();
  MarkInitialized();
  return Record(Status::kOk);
}

double RssiGaussianSumUkf::HexGrid(double spacing, double radius,
                                   std::vector<Eigen::Vector2d>* out) const {
  // Rows spacing * sqrt(3)/2 apart, every other row shifted by spacing / 2.
  double s = spacing;
  for (;;) {
    out->clear();
    const double dy = s * std::sqrt(3.0) / 2.0;
    const int rows = static_cast<int>(std::floor(radius / dy));
    const int cols = static_cast<int>(std::floor(radius / s)) + 1;
    for (int i = -rows; i <= rows; ++i) {
      const double off = (i & 1) ? 0.5 * s : 0.0;
      for (int j = -cols; j <= cols; ++j) {
        const Eigen::Vector2d c(j * s + off, i * dy);
        if (c.norm() <= radius) out->push_back(c);
      }
    }
    if (static_cast<int>(out->size()) <= options_.max_components) return s;
    s *= 1.1;
  }
}

Status RssiGaussianSumUkf::InitializeGaussian(const Vec4& mean, const Mat4& cov) {
  if (!weights_ok_ || !ValidGaussian(mean, cov)) return Record(Status::kInvalidInput);
  const double sd = options_.sigma_fraction * options_.spacing_m;
  const Eigen::Matrix2d pp =
      0.5 * (cov.topLeftCorner<2, 2>() + cov.topLeftCorner<2, 2>().transpose());
  // The spread left for the component means: pp - sd^2 I, if it is positive definite.
  Eigen::Matrix2d spread = pp - sd * sd * Eigen::Matrix2d::Identity();
  Eigen::LLT<Eigen::Matrix2d> llt(spread);
  if (llt.info() != Eigen::Success || !(spread.determinant() > 0)) {
    return Reset(mean, cov);  // already narrower than one component: a plain UKF
  }
  // Grid in whitened coordinates u (spread = L L^T, offset = L u), spacing chosen so neighbouring
  // components are about `spacing_m` apart along the narrower axis.
  const Eigen::Matrix2d l = llt.matrixL();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(spread);
  const double unit = options_.spacing_m / std::sqrt(es.eigenvalues().maxCoeff());
  std::vector<Eigen::Vector2d> grid;
  HexGrid(unit, 3.5, &grid);
  Mat4 p = 0.5 * (cov + cov.transpose());
  p.topLeftCorner<2, 2>() = sd * sd * Eigen::Matrix2d::Identity();
  // Keep the cross-covariances of position with kappa/alpha out: components are position slices.
  p.topRightCorner<2, 2>().setZero();
  p.bottomLeftCorner<2, 2>().setZero();
  if (options_.fix_radio) p.bottomRightCorner<2, 2>().setZero();
  comp_.clear();
  for (const auto& u : grid) {
    const Eigen::Vector2d d = l * u;
    Vec4 x = mean;
    x.head<2>() += d;
    comp_.push_back(Component{x, p, -0.5 * u.squaredNorm()});
  }
  Normalize(&comp_);
  since_merge_ = 0;
  ComputeMoments();
  MarkInitialized();
  return Record(Status::kOk);
}

Status RssiGaussianSumUkf::DoPredict(double dt_s) {
  const double f = dt_s / tuning_.step_s;
  Mat4 q = tuning_.q * f;
  if (options_.fix_radio) {
    q.bottomRightCorner<2, 2>().setZero();
    q.topRightCorner<2, 2>().setZero();
    q.bottomLeftCorner<2, 2>().setZero();
  }
  for (auto& c : comp_) c.p += q;
  ComputeMoments();
  return Status::kOk;
}

Status RssiGaussianSumUkf::UpdateComponent(const Component& in, double z, const Vec3& s, double r,
                                           Component* out) const {
  Innovation inn;
  Status st;
  *out = in;
  if (options_.fix_radio) {
    Eigen::Vector2d x = in.x.head<2>();
    Eigen::Matrix2d p = in.p.topLeftCorner<2, 2>();
    const double kappa = in.x[2], alpha = in.x[3];
    const auto h = [&](const Eigen::Vector2d& v) {
      return models::RssiPredict(Vec4(v[0], v[1], kappa, alpha), s);
    };
    st = UnscentedUpdate<2>(w2_, h, z, r, /*angular=*/false, &x, &p, &inn);
    if (st == Status::kOk) {
      out->x.head<2>() = x;
      out->p.topLeftCorner<2, 2>() = p;
    }
  } else {
    const auto h = [&s](const Vec4& v) { return models::RssiPredict(v, s); };
    st = UnscentedUpdate<4>(w4_, h, z, r, /*angular=*/false, &out->x, &out->p, &inn);
  }
  if (st != Status::kOk) return st;
  out->logw = in.logw - 0.5 * (inn.nu * inn.nu / inn.pzz + std::log(inn.pzz) + kLog2Pi);
  return Status::kOk;
}

void RssiGaussianSumUkf::Normalize(std::vector<Component>* c) const {
  double mx = -INFINITY;
  for (const auto& k : *c) mx = std::max(mx, k.logw);
  // Prune: far below the best component.
  c->erase(std::remove_if(
               c->begin(), c->end(),
               [&](const Component& k) { return !(k.logw >= mx - options_.prune_log_ratio); }),
           c->end());
  double sum = 0;
  for (const auto& k : *c) sum += std::exp(k.logw - mx);
  const double lse = mx + std::log(sum);
  for (auto& k : *c) k.logw -= lse;
}

Status RssiGaussianSumUkf::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  next_.clear();
  for (const auto& c : comp_) {
    Component out;
    if (UpdateComponent(c, rssi_dbm, sensor, r_db2, &out) == Status::kOk &&
        std::isfinite(out.logw)) {
      next_.push_back(out);
    }
  }
  if (next_.empty()) return Status::kNumericalFailure;
  Normalize(&next_);
  comp_.swap(next_);
  if (comp_.size() > 1 && ++since_merge_ >= options_.merge_every) {
    since_merge_ = 0;
    Merge();
  }
  ComputeMoments();
  return Status::kOk;
}

void RssiGaussianSumUkf::Merge() {
  // Greedy: the heaviest component absorbs the ones close to it (position Mahalanobis distance),
  // by moment matching; repeat with the next remaining one.
  std::sort(comp_.begin(), comp_.end(),
            [](const Component& a, const Component& b) { return a.logw > b.logw; });
  next_.clear();
  std::vector<Component>& src = comp_;
  const size_t n = src.size();
  // Reuse the logw sign bit as "taken": mark by setting logw to NaN.
  for (size_t i = 0; i < n; ++i) {
    if (std::isnan(src[i].logw)) continue;
    const Component& a = src[i];
    double wsum = std::exp(a.logw);
    Vec4 m = wsum * a.x;
    Mat4 s2 = wsum * (a.p + a.x * a.x.transpose());
    for (size_t j = i + 1; j < n; ++j) {
      if (std::isnan(src[j].logw)) continue;
      const Eigen::Vector2d d = (src[j].x - a.x).head<2>();
      const Eigen::Matrix2d ps = (a.p + src[j].p).topLeftCorner<2, 2>();
      const double det = ps(0, 0) * ps(1, 1) - ps(0, 1) * ps(1, 0);
      if (!(det > 0)) continue;
      const double d2 =
          (ps(1, 1) * d[0] * d[0] - 2 * ps(0, 1) * d[0] * d[1] + ps(0, 0) * d[1] * d[1]) / det;
      const double w = std::exp(src[j].logw);
      if (d2 < options_.merge_mahalanobis2 ||
          (d2 < options_.absorb_mahalanobis2 &&
           w < options_.absorb_weight_ratio * std::exp(a.logw))) {
        wsum += w;
        m += w * src[j].x;
        s2 += w * (src[j].p + src[j].x * src[j].x.transpose());
        src[j].logw = NAN;
      }
    }
    Component merged;
    merged.x = m / wsum;
    merged.p = s2 / wsum - merged.x * merged.x.transpose();
    merged.logw = std::log(wsum);
    if (!SymmetrizeAndCheck<4>(&merged.p) && !options_.fix_radio) merged = a;
    if (options_.fix_radio) {
      Eigen::Matrix2d pp = merged.p.topLeftCorner<2, 2>();
      if (!SymmetrizeAndCheck<2>(&pp)) {
        merged = a;
      } else {
        merged.p.setZero();
        merged.p.topLeftCorner<2, 2>() = pp;
      }
    }
    next_.push_back(merged);
  }
  comp_.swap(next_);
  Normalize(&comp_);
}

void RssiGaussianSumUkf::ComputeMoments() {
  Vec4 m = Vec4::Zero();
  double wsum = 0;
  for (const auto& c : comp_) {
    const double w = std::exp(c.logw);
    wsum += w;
    m += w * c.x;
  }
  m /= wsum;
  Mat4 p = Mat4::Zero();
  for (const auto& c : comp_) {
    const Vec4 d = c.x - m;
    p += std::exp(c.logw) * (c.p + d * d.transpose());
  }
  mean_ = m;
  cov_ = p / wsum;
}

}  // namespace meshsense::estimation
