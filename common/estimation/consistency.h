#pragma once
/// Consistency and bounds (thesis ch. 5.2.3, eq. 5.4-5.5): position NEES e^T P_pos^-1 e with 2
/// degrees of freedom, the ANEES interval of a consistent filter, and the Cramer-Rao bound of a
/// trajectory: J = P0^-1 + sum_i H_i^T H_i / sigma^2 at the truth, RMSE_pos >=
/// sqrt(trace([J^-1]_pos)).

#include <vector>

#include "common/estimation/estimator.h"

namespace meshsense::estimation {

/// Position NEES of an estimate (first two states); NaN if the position block is not positive
/// definite or an input is not finite.
double PositionNees(const Vec4& estimate, const Mat4& cov, const Vec4& truth);

/// Standard normal quantile (inverse CDF), p in (0, 1).
double NormalQuantile(double p);
/// Chi-square quantile with dof degrees of freedom (Wilson-Hilferty; 0.1% accurate for dof >= 10).
double ChiSquareQuantile(double p, int dof);

struct Interval {
  double lo = 0, hi = 0;
  bool Contains(double v) const { return v >= lo && v <= hi; }
};
/// Two-sided `confidence` interval of the ANEES of a consistent filter over `runs` Monte Carlo
/// runs (the sum of runs NEES values is chi-square with runs * dof degrees of freedom). For
/// 50 runs and 2 dof at 95%: [1.48, 2.59]; 100 runs: [1.63, 2.41].
Interval AneesInterval(int runs, int dof = 2, double confidence = 0.95);

/// Fisher information sum_i H_i^T H_i / sigma^2 of RSSI measurements at the sensor positions,
/// evaluated at the truth, plus P0^-1 if p0 is given.
Mat4 RssiInformation(const std::vector<Vec3>& sensors, const Vec4& truth, double sigma_db,
                     const Mat4* p0 = nullptr);
/// sqrt(trace([J^-1]_pos)) [m]; infinity if J is not positive definite.
double CrlbPositionRmse(const Mat4& information);

}  // namespace meshsense::estimation
