#include "common/models/bearing.h"

#include <cmath>

namespace meshsense::models {

double BearingPredict(const Eigen::Vector4d& x, const Eigen::Vector2d& s) {
  return std::atan2(x[1] - s[1], x[0] - s[0]);
}

Eigen::RowVector4d BearingJacobian(const Eigen::Vector4d& x, const Eigen::Vector2d& s) {
  const double dx = x[0] - s[0], dy = x[1] - s[1];
  const double r2 = dx * dx + dy * dy;
  if (r2 < 1e-12) return Eigen::RowVector4d::Zero();
  return Eigen::RowVector4d(-dy / r2, dx / r2, 0.0, 0.0);
}

Eigen::Matrix4d CvTransition(double dt) {
  Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
  f(0, 2) = dt;
  f(1, 3) = dt;
  return f;
}

Eigen::Matrix4d CvProcessNoise(double pos_std, double vel_std) {
  return Eigen::Vector4d(pos_std * pos_std, pos_std * pos_std, vel_std * vel_std, vel_std * vel_std)
      .asDiagonal();
}

}  // namespace meshsense::models
