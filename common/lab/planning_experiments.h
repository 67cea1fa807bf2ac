#pragma once
/// The thesis's planning experiments as reusable set-ups (chapter 3.3 and 6.3), and the summary
/// statistics the lab reports. Every set-up is a pure function of its seed.

#include <cstdint>
#include <vector>

#include "common/planning/scenario.h"

namespace meshsense::planning {

/// Quantile q in [0, 1] with linear interpolation between order statistics (NaN when empty).
double Quantile(std::vector<double> v, double q);

/// Summary of J(u^h) / J(u^c) over runs (the keys of `meshsense-lab hierarchy`).
struct RatioStats {
  int runs = 0;
  double min = 0;
  double p10 = 0;
  double median = 0;
  double mean = 0;
  double frac_ge_0_85 = 0;
  double frac_ge_0_95 = 0;
  double frac_lt_0_5 = 0;
};
RatioStats SummariseRatios(const std::vector<double>& ratios);

/// Aircraft n of the thesis's experiments at (x, y) heading psi: even n a Tempest (100 m AGL,
/// 18 m/s, 18 deg/s), odd n a Skywalker X8 (120 m, 14 m/s, 23.2 deg/s).
VehicleState ExperimentAircraft(int n, double x, double y, double psi);

/// Ch. 3.3.1 (Fig. 3.3): 3 aircraft starting 420-600 m from the base (the dropout region of the
/// link fit, beta 0.05-0.5) with random headings, 3 RSSI emitters within 300 m of the base with
/// the thesis's P0 (mean 50 m off the truth), direct communication, `steps` steps of `dt_s`.
Scenario UtilityCheckScenario(uint64_t seed, int steps = 3, double dt_s = 5.0);

/// Ch. 3.3.2 (Fig. 3.6): 3 aircraft (Tempest, Skywalker, Tempest) starting anywhere in a 1.4 km
/// square around the base, bearings-only tracking of 3 targets (one stationary, two moving at
/// 3-4 m/s), 60 s horizon at 1 Hz. The bearing variance includes a 5 m sensor position error
/// (Scenario::bearing_sensor_sigma_m; without it a 1 Hz sample that happens to fall metres from a
/// target's mean is worth more than the rest of the flight, and the optimum becomes a lottery).
Scenario HierarchyScenario(uint64_t seed, Comm comm, int steps = 60);

/// Fig. 3.8: a relay chain. One RSSI emitter 1750 m from the base; 4 aircraft in 4 zones spaced
/// 400 m apart on the line from the base to the emitter, vehicle n in zone n (vehicle 0 nearest
/// the base), multi-hop communication.
Scenario RelayChainScenario(uint64_t seed, int steps = 10);

/// The optimiser comparison's problem: the second vehicle's plan in a two-aircraft multi-hop epoch
/// (10 steps of 1 s, 5 measurements per step) over 3 RSSI emitters with the thesis's P0, the
/// first vehicle flying the random plan `*fixed` (both vehicles 200-700 m from the base).
Scenario OptimizerScenario(uint64_t seed, std::vector<double>* fixed);

}  // namespace meshsense::planning
