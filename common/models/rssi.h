#pragma once
/// RSSI of a stationary emitter (thesis eq. 2.19-2.23, A.10, corrected sign): state
/// x = [x_m, y_m, kappa_dbm, alpha], emitter on the ground (z = 0), sensor at s = [x, y, z] in the
/// local frame (x North, y East, z Up). Ranges are 3-D [m].

#include <Eigen/Core>

namespace meshsense::models {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using Vec3 = Eigen::Vector3d;
using Row4 = Eigen::RowVector4d;

/// Smallest range the models use [m]: keeps log10(r) and 1/r^2 finite if a sensor sits on an
/// emitter.
inline constexpr double kMinRangeM = 1.0;

/// 3-D range from the emitter (ground) at (x[0], x[1], 0) to the sensor s [m], at least kMinRangeM.
double Range(const Vec4& x, const Vec3& s);

/// Predicted RSSI h(x, s) = kappa - 10 alpha log10(r) [dBm].
double RssiPredict(const Vec4& x, const Vec3& s);

/// dh/dx at x (eq. A.10 with the corrected sign), and h itself through `h` if given.
Row4 RssiJacobian(const Vec4& x, const Vec3& s, double* h = nullptr);

/// RFM22B receiver byte to dBm (eq. 4.1): 0.51 * byte - 123.1.
double ReceiverByteToDbm(int byte);
/// The byte the receiver would report for a power [dBm] (rounded, clamped to 0..255).
int DbmToReceiverByte(double dbm);

/// Truth of the thesis's simulations (ch. 3.3.1).
inline constexpr double kKappaTruth = 11.5;
inline constexpr double kAlphaTruth = 3.5;
inline constexpr double kSigmaDb = 2.9;

}  // namespace meshsense::models
