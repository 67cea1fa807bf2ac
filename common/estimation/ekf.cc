#include "common/estimation/ekf.h"

#include <cmath>

namespace meshsense::estimation {

Status RssiEkf::DoReset(const Vec4& mean, const Mat4& cov) {
  x_ = mean;
  p_ = 0.5 * (cov + cov.transpose());
  return Status::kOk;
}

Status RssiEkf::DoPredict(double dt_s) {
  Mat4 p = p_ + tuning_.q * (dt_s / tuning_.step_s);
  if (!SymmetrizeAndCheck<4>(&p)) return Status::kNumericalFailure;
  p_ = p;
  return Status::kOk;
}

Status RssiEkf::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  double h = 0;
  const models::Row4 hj = models::RssiJacobian(x_, sensor, &h);
  const Vec4 pht = p_ * hj.transpose();
  const double s = hj.dot(pht) + r_db2;
  if (!(s > 0) || !std::isfinite(s)) return Status::kNumericalFailure;
  const Vec4 k = pht / s;
  const Vec4 x = x_ + k * (rssi_dbm - h);
  const Mat4 a = Mat4::Identity() - k * hj;
  Mat4 p = a * p_ * a.transpose() + (r_db2 * k) * k.transpose();
  if (!x.allFinite() || !SymmetrizeAndCheck<4>(&p)) return Status::kNumericalFailure;
  x_ = x;
  p_ = p;
  return Status::kOk;
}

}  // namespace meshsense::estimation
