#pragma once
/// Bearings-only tracking of one moving ground target (thesis eq. 2.24-2.26): state
/// [x, y, vx, vy] with constant velocity, process noise models::CvProcessNoise per step
/// (1 m, 0.1 m/s), bearing theta = atan2(y - ys, x - xs) with sigma 10 deg. Innovations are wrapped
/// to (-pi, pi]. EKF (Joseph form) and UKF behind one small interface; the same status rules as
/// the RSSI filters: bad input or a failed update returns a Status and leaves the state unchanged.

#include <Eigen/Core>

#include "common/estimation/estimator.h"
#include "common/estimation/unscented.h"

namespace meshsense::estimation {

struct BearingTuning {
  double pos_std_m = 1.0;  ///< process noise per step of step_s
  double vel_std_mps = 0.1;
  double step_s = 1.0;
  double sigma_rad = models::kBearingSigmaRad;
};

class BearingEstimator {
 public:
  explicit BearingEstimator(const BearingTuning& t) : tuning_(t) {}
  virtual ~BearingEstimator() = default;
  virtual const char* name() const = 0;

  Status Reset(const Vec4& mean, const Mat4& cov);
  /// x = F(dt) x, P = F P F^T + Q * dt / step_s.
  Status Predict(double dt_s);
  /// Bearing [rad] from the sensor (x, y) [m]; variance r_rad2 (<= 0: the tuning's sigma^2).
  Status Update(double bearing_rad, const Eigen::Vector2d& sensor, double r_rad2 = 0);

  Vec4 mean() const { return x_; }
  Mat4 covariance() const { return p_; }
  Status status() const { return status_; }
  bool initialized() const { return initialized_; }

 protected:
  virtual Status DoUpdate(double z, const Eigen::Vector2d& sensor, double r) = 0;
  BearingTuning tuning_;
  Vec4 x_ = Vec4::Zero();
  Mat4 p_ = Mat4::Identity();

 private:
  Status Record(Status s) { return status_ = s; }
  Status status_ = Status::kNotInitialized;
  bool initialized_ = false;
};

class BearingsEkf final : public BearingEstimator {
 public:
  explicit BearingsEkf(const BearingTuning& t = {}) : BearingEstimator(t) {}
  const char* name() const override { return "bearings-ekf"; }

 protected:
  Status DoUpdate(double z, const Eigen::Vector2d& sensor, double r) override;
};

class BearingsUkf final : public BearingEstimator {
 public:
  explicit BearingsUkf(const BearingTuning& t = {}, const UkfParams& params = UkfParams::Default());
  const char* name() const override { return "bearings-ukf"; }

 protected:
  Status DoUpdate(double z, const Eigen::Vector2d& sensor, double r) override;

 private:
  UnscentedWeights w_;
  bool weights_ok_;
};

}  // namespace meshsense::estimation
