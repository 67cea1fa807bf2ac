#pragma once
/// Fixed-altitude, fixed-airspeed aircraft under turn-rate control (thesis eq. 2.27-2.28): the
/// exact solution of the unicycle over a step with constant turn rate u [rad/s].

#include <string>

namespace meshsense::models {

struct Pose2 {
  double x_m = 0;      ///< North [m]
  double y_m = 0;      ///< East [m]
  double psi_rad = 0;  ///< heading from North towards East [rad]
};

/// sinc(a) = sin(a)/a, sinc(0) = 1 (series near 0).
double Sinc(double a);

/// One exact step: x += v0 sinc(u dt/2) cos(psi + u dt/2) dt, y likewise with sin, psi += u dt.
Pose2 UnicycleStep(const Pose2& s, double u_rps, double v0_mps, double dt_s);

struct Airframe {
  std::string name;
  double v0_mps;         ///< commanded airspeed
  double omega_max_rps;  ///< turn-rate bound from the maximum bank angle
  double max_bank_rad;

  static Airframe Tempest();      ///< 18 m/s, 18.0 deg/s
  static Airframe SkywalkerX8();  ///< 14 m/s, 23.2 deg/s (30 deg bank)
  /// By name ("tempest", "skywalker-x8"); throws std::invalid_argument otherwise.
  static Airframe ByName(const std::string& name);
};

/// Coordinated-turn bank angle for a turn rate at airspeed v: atan(v omega / g) [rad].
double BankForTurnRate(double v_mps, double omega_rps);
/// Turn rate of a coordinated turn at a bank angle: g tan(phi) / v [rad/s].
double TurnRateForBank(double v_mps, double bank_rad);

inline constexpr double kGravity = 9.80665;
inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace meshsense::models
