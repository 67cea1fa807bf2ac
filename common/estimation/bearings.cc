#include "common/estimation/bearings.h"

#include <cmath>

#include "common/models/bearing.h"

namespace meshsense::estimation {

Status BearingEstimator::Reset(const Vec4& mean, const Mat4& cov) {
  if (!ValidGaussian(mean, cov)) return Record(Status::kInvalidInput);
  x_ = mean;
  p_ = 0.5 * (cov + cov.transpose());
  initialized_ = true;
  return Record(Status::kOk);
}

Status BearingEstimator::Predict(double dt_s) {
  if (!initialized_) return Record(Status::kNotInitialized);
  if (!std::isfinite(dt_s) || dt_s < 0 || dt_s > kMaxDtS) return Record(Status::kInvalidInput);
  const Mat4 f = models::CvTransition(dt_s);
  const Mat4 q =
      models::CvProcessNoise(tuning_.pos_std_m, tuning_.vel_std_mps) * (dt_s / tuning_.step_s);
  const Vec4 x = f * x_;
  Mat4 p = f * p_ * f.transpose() + q;
  if (!x.allFinite() || !SymmetrizeAndCheck<4>(&p)) return Record(Status::kNumericalFailure);
  x_ = x;
  p_ = p;
  return Record(Status::kOk);
}

Status BearingEstimator::Update(double bearing_rad, const Eigen::Vector2d& sensor, double r_rad2) {
  if (!initialized_) return Record(Status::kNotInitialized);
  if (!std::isfinite(bearing_rad) || std::abs(bearing_rad) > 100.0 || !sensor.allFinite() ||
      sensor.cwiseAbs().maxCoeff() > kMaxCoordinateM || !std::isfinite(r_rad2)) {
    return Record(Status::kInvalidInput);
  }
  const double r = r_rad2 > 0 ? r_rad2 : tuning_.sigma_rad * tuning_.sigma_rad;
  return Record(DoUpdate(models::WrapAngle(bearing_rad), sensor, r));
}

Status BearingsEkf::DoUpdate(double z, const Eigen::Vector2d& sensor, double r) {
  const Eigen::RowVector4d h = models::BearingJacobian(x_, sensor);
  if (h.isZero()) return Status::kNumericalFailure;  // sensor on the target: bearing undefined
  const double nu = models::WrapAngle(z - models::BearingPredict(x_, sensor));
  const Vec4 pht = p_ * h.transpose();
  const double s = h.dot(pht) + r;
  if (!(s > 0) || !std::isfinite(s)) return Status::kNumericalFailure;
  const Vec4 k = pht / s;
  const Vec4 x = x_ + k * nu;
  const Mat4 a = Mat4::Identity() - k * h;
  Mat4 p = a * p_ * a.transpose() + (r * k) * k.transpose();
  if (!x.allFinite() || !SymmetrizeAndCheck<4>(&p)) return Status::kNumericalFailure;
  x_ = x;
  p_ = p;
  return Status::kOk;
}

BearingsUkf::BearingsUkf(const BearingTuning& t, const UkfParams& params) : BearingEstimator(t) {
  weights_ok_ = UnscentedWeights::For(4, params, &w_);
}

Status BearingsUkf::DoUpdate(double z, const Eigen::Vector2d& sensor, double r) {
  if (!weights_ok_) return Status::kInvalidInput;
  const auto h = [&sensor](const Vec4& x) { return models::BearingPredict(x, sensor); };
  return UnscentedUpdate<4>(w_, h, z, r, /*angular=*/true, &x_, &p_);
}

}  // namespace meshsense::estimation
