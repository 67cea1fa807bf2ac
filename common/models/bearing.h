#pragma once
/// Bearings-only tracking of a moving ground target (thesis eq. 2.24-2.26): state
/// x = [x_m, y_m, vx_mps, vy_mps], constant velocity; bearing theta = atan2(y - ys, x - xs), the
/// angle from North towards East, innovations wrapped to (-pi, pi].

#include <Eigen/Core>

#include "common/util/units.h"

namespace meshsense::models {

/// Wraps an angle to (-pi, pi].
using ::meshsense::WrapAngle;  // common/util/units.h

/// Bearing from sensor (xs, ys) to the target [rad].
double BearingPredict(const Eigen::Vector4d& x, const Eigen::Vector2d& s);
/// d theta / dx; zero when the sensor sits on the target.
Eigen::RowVector4d BearingJacobian(const Eigen::Vector4d& x, const Eigen::Vector2d& s);

/// Constant-velocity transition over dt [s].
Eigen::Matrix4d CvTransition(double dt);
/// Process noise: std pos_std [m] on position and vel_std [m/s] on velocity per step (diagonal,
/// thesis 2.2.2.2: 1 m and 0.1 m/s).
Eigen::Matrix4d CvProcessNoise(double pos_std = 1.0, double vel_std = 0.1);

inline constexpr double kBearingSigmaRad = 10.0 * 3.14159265358979323846 / 180.0;

}  // namespace meshsense::models
