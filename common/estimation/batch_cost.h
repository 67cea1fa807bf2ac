#pragma once
/// Ceres cost functions of the RSSI batch smoother. Residual of one measurement (normalised by its
/// standard deviation sigma): e = (h(x, s) - z) / sigma, h = kappa - 10 alpha log10(r), r the 3-D
/// range (at least models::kMinRangeM). Three shapes of the same least-squares problem, with
/// analytic Jacobians:
///  - RssiResidual: one SizedCostFunction<1, 4> per measurement (simple, but Ceres then pays its
///    per-block overhead for every measurement);
///  - RssiBatchCost: all of an emitter's n measurements as one block of n residuals;
///  - RssiCompressedCost: the same n residuals in square-root-information form, one block of 5:
///    at x, with J the n x 4 Jacobian and e the residuals, it returns J~ = [R; 0] and
///    e~ = [R^-T J^T e; sqrt(|e|^2 - |R^-T J^T e|^2)] where R^T R = J^T J. Then J~^T J~ = J^T J,
///    J~^T e~ = J^T e and |e~| = |e|: cost, gradient, Gauss-Newton matrix, Jacobi scaling and model
///    reduction are those of the full problem, so Levenberg-Marquardt takes the same steps, while
///    Ceres handles 5 rows instead of n (what BatchSmoother uses by default).

#include <cmath>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>
#include <Eigen/Core>

#include "common/models/rssi.h"

namespace meshsense::estimation {

/// Robust losses rho(s) of a squared normalised residual s, scale c [sigmas]:
/// Huber rho = s (s <= c^2), 2 c sqrt(s) - c^2 otherwise; Cauchy rho = c^2 log(1 + s / c^2).
/// The same definitions as ceres::HuberLoss and ceres::CauchyLoss.
enum class RobustLoss { kNone, kHuber, kCauchy };

/// One measurement, analytic Jacobian.
class RssiResidual final : public ceres::SizedCostFunction<1, 4> {
 public:
  RssiResidual(double z_dbm, const models::Vec3& sensor, double sigma_db)
      : z_(z_dbm), s_(sensor), w_(1.0 / sigma_db) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double z_;
  models::Vec3 s_;
  double w_;
};

/// The same residual as a templated functor, for ceres::AutoDiffCostFunction (tests).
struct RssiResidualFunctor {
  double z, sx, sy, sz, w;
  template <typename T>
  bool operator()(const T* x, T* e) const {
    using std::log;
    using std::max;
    const T dx = x[0] - sx, dy = x[1] - sy;
    T r2 = dx * dx + dy * dy + sz * sz;
    if (r2 < T(models::kMinRangeM * models::kMinRangeM))
      r2 = T(models::kMinRangeM * models::kMinRangeM);
    const T h = x[2] - 5.0 * x[3] * log(r2) / std::log(10.0);
    e[0] = (h - z) * w;
    return true;
  }
};

/// All measurements of one emitter in one residual block of n residuals over [x, y, kappa, alpha].
/// The arrays are not copied: they must outlive the cost function. With a robust loss the residual
/// is replaced by sign(e) sqrt(rho(e^2)), so 1/2 sum of squares is 1/2 sum rho(e_i^2): the same
/// objective as Ceres's LossFunction applied per measurement, evaluated exactly in one block.
/// Evaluate uses internal scratch buffers (vectorised logarithms): one Evaluate at a time.
class RssiBatchCost final : public ceres::CostFunction {
 public:
  /// sx, sy, sz: sensor positions [m]; z: RSSI [dBm]; w: 1/sigma [1/dB]; n measurements.
  RssiBatchCost(const double* sx, const double* sy, const double* sz, const double* z,
                const double* w, int n, RobustLoss loss = RobustLoss::kNone, double scale = 2.0);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  /// J^T J at x (the Gauss-Newton information of these residuals), without allocating.
  Eigen::Matrix4d Information(const double* x) const;
  /// The normal equations at x in one pass, without forming J: h = J^T J, g = J^T e, ee = |e|^2.
  void NormalEquations(const double* x, Eigen::Matrix4d* h, Eigen::Vector4d* g, double* ee) const;
  /// |e|^2 at x.
  double SquaredNorm(const double* x) const;

 private:
  void Prepare(double ex, double ey) const;
  const double *sx_, *sy_, *sz_, *z_, *w_;
  int n_;
  RobustLoss loss_;
  double c_;
  mutable Eigen::ArrayXd r2_, l_, inv_r2_, e_;
  // Ceres evaluates the cost at a trial point, then the Jacobian at the same point once the step
  // is accepted: the ranges and logarithms of the last position are reused.
  mutable double last_xy_[2] = {0, 0};
  mutable bool cached_ = false;
};

/// All n measurements of one emitter compressed to 5 residuals (see the top of this file). The
/// arrays are not copied. One Evaluate at a time (internal scratch buffers).
class RssiCompressedCost final : public ceres::CostFunction {
 public:
  RssiCompressedCost(const double* sx, const double* sy, const double* sz, const double* z,
                     const double* w, int n, RobustLoss loss = RobustLoss::kNone,
                     double scale = 2.0);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  /// J^T J of the n residuals at x.
  Eigen::Matrix4d Information(const double* x) const { return full_.Information(x); }

 private:
  RssiBatchCost full_;
};

}  // namespace meshsense::estimation
