#pragma once
// Random planning problems for the planning tests (fixed seeds in the tests).

#include <cmath>

#include "common/planning/rng.h"
#include "common/planning/scenario.h"

namespace meshsense::planning::test {

/// Vehicles 250-650 m from the base (the dropout region of the thesis's link fit), random
/// headings, Tempest or Skywalker airframes at 100 or 120 m; targets within 600 m of the base with
/// correlated covariances; RSSI emitters with the thesis's P0 scaled, or bearings-only CV targets.
inline Scenario RandomScenario(Rng* rng, Comm comm, int vehicles, int targets, int steps,
                               bool bearing) {
  Scenario s;
  s.comm = comm;
  s.steps = steps;
  for (int n = 0; n < vehicles; ++n) {
    VehicleState v;
    const double r = rng->Uniform(250, 650), a = rng->Uniform(-M_PI, M_PI);
    v.x_m = r * std::cos(a);
    v.y_m = r * std::sin(a);
    v.z_m = n % 2 ? 120 : 100;
    v.psi_rad = rng->Uniform(-M_PI, M_PI);
    v.v0_mps = n % 2 ? 14 : 18;
    v.omega_max_rps = (n % 2 ? 23.2 : 18.0) * M_PI / 180;
    s.vehicles.push_back(v);
  }
  for (int j = 0; j < targets; ++j) {
    TargetPrior t;
    t.sensor = bearing ? Sensor::kBearing : Sensor::kRssi;
    const double x = rng->Uniform(-600, 600), y = rng->Uniform(-600, 600);
    const double c = rng->Uniform(-0.6, 0.6), f = rng->Uniform(0.3, 1.5);
    if (bearing) {
      t.mean = Vec4(x, y, rng->Uniform(-5, 5), rng->Uniform(-5, 5));
      t.cov = Vec4(2500 * f, 2500, 4, 4 * f).asDiagonal();
      t.cov(0, 1) = t.cov(1, 0) = c * std::sqrt(t.cov(0, 0) * t.cov(1, 1));
    } else {
      t.mean = Vec4(x, y, rng->Uniform(9, 13), rng->Uniform(3, 4));
      t.cov = Vec4(2e4 * f, 2e4, 1e-7, 2e-4 * f).asDiagonal();
      t.cov(0, 1) = t.cov(1, 0) = c * std::sqrt(t.cov(0, 0) * t.cov(1, 1));
    }
    s.targets.push_back(t);
  }
  return s;
}

inline Plan RandomPlan(const Scenario& s, Rng* rng) {
  Plan p(s.vehicles.size(), std::vector<double>(s.steps));
  for (size_t n = 0; n < p.size(); ++n)
    for (double& u : p[n]) u = rng->Uniform(-1, 1) * s.vehicles[n].omega_max_rps;
  return p;
}

}  // namespace meshsense::planning::test
