#include "common/estimation/ukf.h"

#include <cmath>

#include "common/models/rssi.h"

namespace meshsense::estimation {

RssiUkf::RssiUkf(const RssiTuning& tuning, const UkfParams& params)
    : RssiEstimator(tuning), params_(params) {
  weights_ok_ = UnscentedWeights::For(4, params_, &w_);
}

Status RssiUkf::DoReset(const Vec4& mean, const Mat4& cov) {
  if (!weights_ok_) return Status::kInvalidInput;
  x_ = mean;
  p_ = 0.5 * (cov + cov.transpose());
  return Status::kOk;
}

Status RssiUkf::DoPredict(double dt_s) {
  Mat4 p = p_ + tuning_.q * (dt_s / tuning_.step_s);
  if (!SymmetrizeAndCheck<4>(&p)) return Status::kNumericalFailure;
  p_ = p;
  return Status::kOk;
}

Status RssiUkf::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  const auto h = [&sensor](const Vec4& x) { return models::RssiPredict(x, sensor); };
  return UnscentedUpdate<4>(w_, h, rssi_dbm, r_db2, /*angular=*/false, &x_, &p_);
}

RssiUkf2::RssiUkf2(const RssiTuning& tuning, const UkfParams& params)
    : RssiEstimator(tuning), params_(params) {
  weights_ok_ = UnscentedWeights::For(2, params_, &w_);
}

Mat4 RssiUkf2::covariance() const {
  Mat4 c = Mat4::Zero();
  c.topLeftCorner<2, 2>() = p_;
  return c;
}

Status RssiUkf2::DoReset(const Vec4& mean, const Mat4& cov) {
  if (!weights_ok_) return Status::kInvalidInput;
  x_ = mean.head<2>();
  p_ = 0.5 * (cov.topLeftCorner<2, 2>() + cov.topLeftCorner<2, 2>().transpose());
  kappa_ = mean[2];
  alpha_ = mean[3];
  return Status::kOk;
}

Status RssiUkf2::DoPredict(double dt_s) {
  Eigen::Matrix2d p = p_ + tuning_.q.topLeftCorner<2, 2>() * (dt_s / tuning_.step_s);
  if (!SymmetrizeAndCheck<2>(&p)) return Status::kNumericalFailure;
  p_ = p;
  return Status::kOk;
}

Status RssiUkf2::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  const double kappa = kappa_, alpha = alpha_;
  const auto h = [&](const Eigen::Vector2d& p) {
    return models::RssiPredict(Vec4(p[0], p[1], kappa, alpha), sensor);
  };
  return UnscentedUpdate<2>(w_, h, rssi_dbm, r_db2, /*angular=*/false, &x_, &p_);
}

}  // namespace meshsense::estimation
