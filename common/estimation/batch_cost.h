#pragma once
/// Ceres cost functions of the RSSI batch smoother. Residual of one measurement (normalised by its
/// standard deviation sigma): e = (h(x, s) - z) / sigma, h = kappa - 10 alpha log10(r), r the 3-D
/// range (at least models::kMinRangeM). Two shapes with the same residuals and analytic Jacobians:
/// RssiResidual, one SizedCostFunction<1, 4> per measurement (simple, but Ceres then pays its
/// per-block overhead for every measurement), and RssiBatchCost, all of an emitter's measurements
/// in one block over the same 4-vector (what BatchSmoother uses).

#include <cmath>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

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
class RssiBatchCost final : public ceres::CostFunction {
 public:
  /// sx, sy, sz: sensor positions [m]; z: RSSI [dBm]; w: 1/sigma [1/dB]; n measurements.
  RssiBatchCost(const double* sx, const double* sy, const double* sz, const double* z,
                const double* w, int n, RobustLoss loss = RobustLoss::kNone, double scale = 2.0);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const double *sx_, *sy_, *sz_, *z_, *w_;
  int n_;
  RobustLoss loss_;
  double c_;
};

}  // namespace meshsense::estimation
