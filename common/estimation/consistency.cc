#include "common/estimation/consistency.h"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "common/models/rssi.h"

namespace meshsense::estimation {

double PositionNees(const Vec4& estimate, const Mat4& cov, const Vec4& truth) {
  const Eigen::Vector2d e = (estimate - truth).head<2>();
  const Eigen::Matrix2d p = cov.topLeftCorner<2, 2>();
  if (!e.allFinite() || !p.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  Eigen::LLT<Eigen::Matrix2d> llt(0.5 * (p + p.transpose()));
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return e.dot(llt.solve(e));
}

double NormalQuantile(double p) {
  if (!(p > 0 && p < 1)) return std::numeric_limits<double>::quiet_NaN();
  // Newton iterations on Phi(x) = 0.5 erfc(-x / sqrt 2), from a logistic starting point.
  double x = std::log(p / (1 - p)) / 1.702;
  for (int i = 0; i < 50; ++i) {
    const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
    const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * 3.14159265358979323846);
    const double step = (cdf - p) / pdf;
    x -= step;
    if (std::abs(step) < 1e-14 * std::max(1.0, std::abs(x))) break;
  }
  return x;
}

double ChiSquareQuantile(double p, int dof) {
  const double k = dof;
  const double z = NormalQuantile(p);
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

Interval AneesInterval(int runs, int dof, double confidence) {
  const double tail = 0.5 * (1.0 - confidence);
  const int k = runs * dof;
  return Interval{ChiSquareQuantile(tail, k) / runs, ChiSquareQuantile(1.0 - tail, k) / runs};
}

Mat4 RssiInformation(const std::vector<Vec3>& sensors, const Vec4& truth, double sigma_db,
                     const Mat4* p0) {
  Mat4 j = Mat4::Zero();
  for (const Vec3& s : sensors) {
    const models::Row4 h = models::RssiJacobian(truth, s);
    j.noalias() += h.transpose() * h;
  }
  j /= sigma_db * sigma_db;
  if (p0) j += p0->inverse();
  return j;
}

double CrlbPositionRmse(const Mat4& information) {
  Eigen::LLT<Mat4> llt(information);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Mat4 c = llt.solve(Mat4::Identity());
  return std::sqrt(c(0, 0) + c(1, 1));
}

}  // namespace meshsense::estimation
