// The cost functions of the batch smoother (docs/estimation.md, "Batch smoother"): the RSSI
// residual of one measurement, the whole batch as one cost with its own normal equations, and the
// compressed batch of summarised cells; the robust losses applied to their residuals.
#include "common/estimation/batch_cost.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace meshsense::estimation {

namespace {
constexpr double kInvLn10 = 0.434294481903251827651;
constexpr double kMinR2 = models::kMinRangeM * models::kMinRangeM;

// rho(s) and d sqrt(rho(e^2)) / de * sign... : returns the robustified residual and the factor
// that multiplies de/dx.
inline void Robustify(RobustLoss loss, double c, double e, double* er, double* f) {
  const double s = e * e;
  const double c2 = c * c;
  switch (loss) {
    case RobustLoss::kNone:
      *er = e;
      *f = 1.0;
      return;
    case RobustLoss::kHuber:
      if (s <= c2) {
        *er = e;
        *f = 1.0;
      } else {
        const double ae = std::abs(e);
        const double rho = 2.0 * c * ae - c2;
        const double sr = std::sqrt(rho);
        *er = e > 0 ? sr : -sr;
        *f = c / sr;  // rho'(s) |e| / sqrt(rho) with rho' = c / |e|
      }
      return;
    case RobustLoss::kCauchy: {
      if (s < 1e-16) {
        *er = e;
        *f = 1.0;
        return;
      }
      const double rho = c2 * std::log1p(s / c2);
      const double sr = std::sqrt(rho);
      *er = e > 0 ? sr : -sr;
      *f = std::abs(e) / ((1.0 + s / c2) * sr);
      return;
    }
  }
}
}  // namespace

bool RssiResidual::Evaluate(double const* const* parameters, double* residuals,
                            double** jacobians) const {
  const double* x = parameters[0];
  const double dx = x[0] - s_[0], dy = x[1] - s_[1];
  const double r2 = std::max(kMinR2, dx * dx + dy * dy + s_[2] * s_[2]);
  const double l10 = 0.5 * kInvLn10 * std::log(r2);  // log10(r)
  residuals[0] = (x[2] - 10.0 * x[3] * l10 - z_) * w_;
  if (jacobians && jacobians[0]) {
    const double k = -10.0 * kInvLn10 * x[3] / r2 * w_;
    jacobians[0][0] = k * dx;
    jacobians[0][1] = k * dy;
    jacobians[0][2] = w_;
    jacobians[0][3] = -10.0 * l10 * w_;
  }
  return true;
}

RssiBatchCost::RssiBatchCost(const double* sx, const double* sy, const double* sz, const double* z,
                             const double* w, int n, RobustLoss loss, double scale)
    : sx_(sx), sy_(sy), sz_(sz), z_(z), w_(w), n_(n), loss_(loss), c_(scale) {
  set_num_residuals(n);
  mutable_parameter_block_sizes()->push_back(4);
  r2_.resize(n);
  l_.resize(n);
  inv_r2_.resize(n);
  e_.resize(n);
}

void RssiBatchCost::Prepare(double ex, double ey) const {
  if (cached_ && ex == last_xy_[0] && ey == last_xy_[1]) return;
  using Arr = Eigen::Map<const Eigen::ArrayXd>;
  const Arr sx(sx_, n_), sy(sy_, n_), sz(sz_, n_);
  r2_ = ((ex - sx).square() + (ey - sy).square() + sz.square()).max(kMinR2);
  l_ = r2_.log();
  inv_r2_ = r2_.inverse();
  last_xy_[0] = ex;
  last_xy_[1] = ey;
  cached_ = true;
}

void RssiBatchCost::NormalEquations(const double* x, Eigen::Matrix4d* h, Eigen::Vector4d* g,
                                    double* ee) const {
  Prepare(x[0], x[1]);
  constexpr double c = 5.0 * kInvLn10;
  const double ka = -2.0 * c * x[3];
  // Upper triangle of sum gi gi^T, sum e gi and sum e^2 with gi = [k dx, k dy, fw, -c l fw],
  // k = ka fw / r^2, in scalar accumulators (one pass, no Jacobian in memory).
  double h00 = 0, h01 = 0, h02 = 0, h03 = 0, h11 = 0, h12 = 0, h13 = 0, h22 = 0, h23 = 0, h33 = 0;
  double g0 = 0, g1 = 0, g2 = 0, g3 = 0, e2 = 0;
  const bool robust = loss_ != RobustLoss::kNone;
  for (int i = 0; i < n_; ++i) {
    double e = (x[2] - c * x[3] * l_[i] - z_[i]) * w_[i];
    double fw = w_[i];
    if (robust) {
      double er = 0, f = 1;
      Robustify(loss_, c_, e, &er, &f);
      e = er;
      fw *= f;
    }
    const double k = ka * fw * inv_r2_[i];
    const double a0 = k * (x[0] - sx_[i]), a1 = k * (x[1] - sy_[i]), a2 = fw;
    const double a3 = -c * l_[i] * fw;
    h00 += a0 * a0;
    h01 += a0 * a1;
    h02 += a0 * a2;
    h03 += a0 * a3;
    h11 += a1 * a1;
    h12 += a1 * a2;
    h13 += a1 * a3;
    h22 += a2 * a2;
    h23 += a2 * a3;
    h33 += a3 * a3;
    g0 += e * a0;
    g1 += e * a1;
    g2 += e * a2;
    g3 += e * a3;
    e2 += e * e;
  }
  *h << h00, h01, h02, h03, h01, h11, h12, h13, h02, h12, h22, h23, h03, h13, h23, h33;
  if (g) *g = Eigen::Vector4d(g0, g1, g2, g3);
  if (ee) *ee = e2;
}

Eigen::Matrix4d RssiBatchCost::Information(const double* x) const {
  Eigen::Matrix4d h;
  NormalEquations(x, &h, nullptr, nullptr);
  return h;
}

double RssiBatchCost::SquaredNorm(const double* x) const {
  Prepare(x[0], x[1]);
  constexpr double c = 5.0 * kInvLn10;
  using Arr = Eigen::Map<const Eigen::ArrayXd>;
  const Arr z(z_, n_), w(w_, n_);
  e_ = (x[2] - (c * x[3]) * l_ - z) * w;
  if (loss_ == RobustLoss::kNone) return e_.square().sum();
  double s = 0;
  for (int i = 0; i < n_; ++i) {
    double er = 0, f = 1;
    Robustify(loss_, c_, e_[i], &er, &f);
    s += er * er;
  }
  return s;
}

bool RssiBatchCost::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  using Arr = Eigen::Map<const Eigen::ArrayXd>;
  const double* x = parameters[0];
  const double ex = x[0], ey = x[1], kappa = x[2], alpha = x[3];
  const Arr sx(sx_, n_), sy(sy_, n_), sz(sz_, n_), z(z_, n_), w(w_, n_);
  // Vectorised: r^2, ln(r^2), and e = (kappa - 10 alpha log10(r) - z) w, 10 log10 r = c ln r^2.
  constexpr double c = 5.0 * kInvLn10;
  Prepare(ex, ey);
  Eigen::Map<Eigen::ArrayXd> res(residuals, n_);
  res = (kappa - (c * alpha) * l_ - z) * w;
  double* jac = (jacobians && jacobians[0]) ? jacobians[0] : nullptr;
  if (loss_ != RobustLoss::kNone) {
    // e_ holds the factor d sqrt(rho(e^2)) / de that multiplies the plain Jacobian.
    for (int i = 0; i < n_; ++i) {
      double er = 0, f = 1;
      Robustify(loss_, c_, res[i], &er, &f);
      res[i] = er;
      e_[i] = f;
    }
  }
  if (!jac) return true;
  // d e / d(x, y) = -2 c alpha (x - xs) / r^2 * w, d e / d kappa = w, d e / d alpha = -c ln r^2 w.
  const double ka = -2.0 * c * alpha;
  for (int i = 0; i < n_; ++i) {
    const double fw = loss_ == RobustLoss::kNone ? w_[i] : w_[i] * e_[i];
    const double k = ka * fw * inv_r2_[i];
    double* row = jac + 4 * i;
    row[0] = k * (ex - sx_[i]);
    row[1] = k * (ey - sy_[i]);
    row[2] = fw;
    row[3] = -c * l_[i] * fw;
  }
  return true;
}

RssiCompressedCost::RssiCompressedCost(const double* sx, const double* sy, const double* sz,
                                       const double* z, const double* w, int n, RobustLoss loss,
                                       double scale)
    : full_(sx, sy, sz, z, w, n, loss, scale) {
  set_num_residuals(5);
  mutable_parameter_block_sizes()->push_back(4);
}

bool RssiCompressedCost::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  double* jac = (jacobians && jacobians[0]) ? jacobians[0] : nullptr;
  Eigen::Map<Eigen::Matrix<double, 5, 1>> r(residuals);
  if (!jac) {
    // Cost only: any vector with the right norm.
    const double ee = full_.SquaredNorm(parameters[0]);
    r.setZero();
    r[0] = std::sqrt(ee);
    return std::isfinite(ee);
  }
  Eigen::Matrix4d h;
  Eigen::Vector4d g;
  double ee = 0;
  full_.NormalEquations(parameters[0], &h, &g, &ee);
  // R with R^T R = H from the eigen-decomposition (H = V L V^T, R = L^1/2 V^T): exists when H is
  // singular too; there q = R^-T g is taken as 0 along null directions (g has no component there).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(h);
  if (es.info() != Eigen::Success) return false;
  const Eigen::Vector4d lam = es.eigenvalues().cwiseMax(0.0);
  const double tiny = 1e-300 + 1e-15 * lam.maxCoeff();
  const Eigen::Vector4d vg = es.eigenvectors().transpose() * g;
  Eigen::Vector4d q;
  for (int i = 0; i < 4; ++i) q[i] = lam[i] > tiny ? vg[i] / std::sqrt(lam[i]) : 0.0;
  r.head<4>() = q;
  r[4] = std::sqrt(std::max(0.0, ee - q.squaredNorm()));
  Eigen::Map<Eigen::Matrix<double, 5, 4, Eigen::RowMajor>> jm(jac);
  jm.topRows<4>() = lam.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
  jm.row(4).setZero();
  return r.allFinite() && jm.allFinite();
}

}  // namespace meshsense::estimation
