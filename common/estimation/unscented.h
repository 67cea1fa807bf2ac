#pragma once
/// The unscented transform of a scalar measurement (Julier and Uhlmann; thesis Appendix A.2.2,
/// eq. A.13-A.21), shared by the RSSI and bearings-only UKFs. 2n+1 sigma points
/// x, x +- gamma * L_i with L the Cholesky factor of P; scaled-UKF parameters:
///   lambda = alpha^2 (n + kappa) - n,  gamma = sqrt(n + lambda),
///   Wm0 = lambda / (n + lambda),  Wc0 = Wm0 + 1 - alpha^2 + beta,  Wi = 1 / (2 (n + lambda)).

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "common/estimation/estimator.h"
#include "common/models/bearing.h"

namespace meshsense::estimation {

/// Sigma-point parameters.
struct UkfParams {
  double alpha = 1.0;
  double beta = 2.0;
  double kappa = 0.0;

  /// The thesis's preset for the 4-state filter: n + lambda = 3 (gamma = sqrt(3)),
  /// Wm0 = -1/3, Wc0 = 5/3, Wi = 1/6, i.e. alpha = 1, beta = 2, kappa = -1.
  static UkfParams Thesis() { return {1.0, 2.0, -1.0}; }
  /// Our default (see docs/estimation.md for the comparison that chose it).
  static UkfParams Default() { return {1.0, 2.0, 0.0}; }
};

struct UnscentedWeights {
  double gamma = 0, wm0 = 0, wc0 = 0, wi = 0;
  /// Weights for an n-dimensional state; false if n + lambda <= 0 or a value is not finite.
  static bool For(int n, const UkfParams& p, UnscentedWeights* w) {
    const double lambda = p.alpha * p.alpha * (n + p.kappa) - n;
    const double c = n + lambda;
    if (!(c > 0) || !std::isfinite(c) || !std::isfinite(p.beta)) return false;
    w->gamma = std::sqrt(c);
    w->wm0 = lambda / c;
    w->wc0 = w->wm0 + 1.0 - p.alpha * p.alpha + p.beta;
    w->wi = 0.5 / c;
    return true;
  }
};

/// Innovation of an update: nu = z - zbar and its variance Pzz (for likelihoods and gating).
struct Innovation {
  double nu = 0;
  double pzz = 0;
};

/// One unscented measurement update of (x, p) with measurement z, variance r and model h(x).
/// With `angular`, sigma-point predictions are unwrapped around the centre's and the innovation is
/// wrapped to (-pi, pi]. Leaves x and p unchanged unless it returns kOk; fills `innovation` if
/// given (also on a covariance failure, when the innovation itself was finite).
template <int N, typename H>
Status UnscentedUpdate(const UnscentedWeights& w, const H& h, double z, double r, bool angular,
                       Eigen::Matrix<double, N, 1>* x, Eigen::Matrix<double, N, N>* p,
                       Innovation* innovation = nullptr) {
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  Eigen::LLT<MatN> llt(*p);
  if (llt.info() != Eigen::Success) return Status::kNumericalFailure;
  const MatN l = w.gamma * llt.matrixL().toDenseMatrix();
  const double z0 = h(*x);
  Eigen::Matrix<double, N, 1> zp, zm;
  for (int i = 0; i < N; ++i) {
    zp[i] = h(VecN(*x + l.col(i)));
    zm[i] = h(VecN(*x - l.col(i)));
  }
  if (angular) {
    for (int i = 0; i < N; ++i) {
      zp[i] = z0 + models::WrapAngle(zp[i] - z0);
      zm[i] = z0 + models::WrapAngle(zm[i] - z0);
    }
  }
  const double zbar = w.wm0 * z0 + w.wi * (zp.sum() + zm.sum());
  const double d0 = z0 - zbar;
  const double pzz =
      r + w.wc0 * d0 * d0 +
      w.wi * ((zp.array() - zbar).square().sum() + (zm.array() - zbar).square().sum());
  if (!(pzz > 0) || !std::isfinite(pzz)) return Status::kNumericalFailure;
  // Pxz = sum Wc_i (X_i - x)(Z_i - zbar); the centre point's deviation is zero.
  const VecN pxz = w.wi * (l * (zp - zm));
  const VecN k = pxz / pzz;
  const double nu = angular ? models::WrapAngle(z - zbar) : z - zbar;
  if (innovation) *innovation = Innovation{nu, pzz};
  const VecN xn = *x + k * nu;
  MatN pn = *p - k * pxz.transpose();
  if (!xn.allFinite() || !SymmetrizeAndCheck<N>(&pn)) return Status::kNumericalFailure;
  *x = xn;
  *p = pn;
  return Status::kOk;
}

}  // namespace meshsense::estimation
