#pragma once
/// Extended Kalman filter for one RSSI emitter (thesis Appendix A.2.1, eq. A.5-A.12): P += Q per
/// step, analytic H (eq. A.10, corrected sign), gain K = P H^T (H P H^T + R)^-1 (corrected: the
/// thesis omits the inverse) and the Joseph-form covariance update
/// P = (I - K H) P (I - K H)^T + K R K^T.

#include "common/estimation/estimator.h"

namespace meshsense::estimation {

class RssiEkf final : public RssiEstimator {
 public:
  explicit RssiEkf(const RssiTuning& tuning = RssiTuning::Thesis()) : RssiEstimator(tuning) {}

  const char* name() const override { return "ekf"; }
  Vec4 mean() const override { return x_; }
  Mat4 covariance() const override { return p_; }

 protected:
  Status DoReset(const Vec4& mean, const Mat4& cov) override;
  Status DoPredict(double dt_s) override;
  Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) override;

 private:
  Vec4 x_ = Vec4::Zero();
  Mat4 p_ = Mat4::Identity();
};

}  // namespace meshsense::estimation
