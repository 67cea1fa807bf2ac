#include "common/models/unicycle.h"

#include <cmath>
#include <stdexcept>

namespace meshsense::models {

double Sinc(double a) {
  if (std::abs(a) < 1e-4) return 1.0 - a * a / 6.0;
  return std::sin(a) / a;
}

Pose2 UnicycleStep(const Pose2& s, double u, double v0, double dt) {
  const double half = 0.5 * u * dt;
  const double d = v0 * Sinc(half) * dt;
  return {s.x_m + d * std::cos(s.psi_rad + half), s.y_m + d * std::sin(s.psi_rad + half),
          s.psi_rad + u * dt};
}

Airframe Airframe::Tempest() { return {"tempest", 18.0, 18.0 * kDegToRad, 30.0 * kDegToRad}; }
Airframe Airframe::SkywalkerX8() {
  return {"skywalker-x8", 14.0, 23.2 * kDegToRad, 30.0 * kDegToRad};
}

Airframe Airframe::ByName(const std::string& name) {
  if (name == "tempest") return Tempest();
  if (name == "skywalker-x8" || name == "skywalker") return SkywalkerX8();
  throw std::invalid_argument("unknown airframe '" + name + "' (tempest, skywalker-x8)");
}

double BankForTurnRate(double v, double omega) { return std::atan(v * omega / kGravity); }
double TurnRateForBank(double v, double bank) { return kGravity * std::tan(bank) / v; }

}  // namespace meshsense::models
