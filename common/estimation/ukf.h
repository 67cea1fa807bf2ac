#pragma once
/// Unscented Kalman filters for one RSSI emitter (thesis Appendix A.2.2): the 4-state filter
/// [x, y, kappa, alpha] and the 2-state variant of Table 5.1 that holds kappa and alpha fixed.
/// After every update P is symmetrised and its Cholesky factorisation checked; an update that
/// fails returns kNumericalFailure and leaves the state as it was.

#include "common/estimation/estimator.h"
#include "common/estimation/unscented.h"

namespace meshsense::estimation {

class RssiUkf final : public RssiEstimator {
 public:
  explicit RssiUkf(const RssiTuning& tuning = RssiTuning::Thesis(),
                   const UkfParams& params = UkfParams::Default());

  const char* name() const override { return "ukf"; }
  Vec4 mean() const override { return x_; }
  Mat4 covariance() const override { return p_; }
  const UkfParams& params() const { return params_; }
  const UnscentedWeights& weights() const { return w_; }

 protected:
  Status DoReset(const Vec4& mean, const Mat4& cov) override;
  Status DoPredict(double dt_s) override;
  Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) override;

 private:
  UkfParams params_;
  UnscentedWeights w_;
  bool weights_ok_;
  Vec4 x_ = Vec4::Zero();
  Mat4 p_ = Mat4::Identity();
};

/// The 2-state UKF: position only; kappa and alpha stay at the values given to Reset. mean()
/// returns [x, y, kappa, alpha]; covariance() has the 2x2 position block and zeros elsewhere.
class RssiUkf2 final : public RssiEstimator {
 public:
  explicit RssiUkf2(const RssiTuning& tuning = RssiTuning::Thesis(),
                    const UkfParams& params = UkfParams::Default());

  const char* name() const override { return "ukf2"; }
  Vec4 mean() const override { return Vec4(x_[0], x_[1], kappa_, alpha_); }
  Mat4 covariance() const override;

 protected:
  Status DoReset(const Vec4& mean, const Mat4& cov) override;
  Status DoPredict(double dt_s) override;
  Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) override;

 private:
  UkfParams params_;
  UnscentedWeights w_;
  bool weights_ok_;
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d p_ = Eigen::Matrix2d::Identity();
  double kappa_ = models::kKappaTruth;
  double alpha_ = models::kAlphaTruth;
};

}  // namespace meshsense::estimation
