#include "common/lab/planning_experiments.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/models/rssi.h"
#include "common/planning/rng.h"

namespace meshsense::planning {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

RatioStats SummariseRatios(const std::vector<double>& r) {
  RatioStats s;
  s.runs = static_cast<int>(r.size());
  if (r.empty()) return s;
  s.min = *std::min_element(r.begin(), r.end());
  s.p10 = Quantile(r, 0.1);
  s.median = Quantile(r, 0.5);
  s.mean = std::accumulate(r.begin(), r.end(), 0.0) / r.size();
  for (double x : r) {
    s.frac_ge_0_85 += x >= 0.85;
    s.frac_ge_0_95 += x >= 0.95;
    s.frac_lt_0_5 += x < 0.5;
  }
  s.frac_ge_0_85 /= r.size();
  s.frac_ge_0_95 /= r.size();
  s.frac_lt_0_5 /= r.size();
  return s;
}

VehicleState ExperimentAircraft(int n, double x, double y, double psi) {
  VehicleState v;
  v.x_m = x;
  v.y_m = y;
  v.psi_rad = psi;
  const bool skywalker = n % 2 == 1;
  v.z_m = skywalker ? 120 : 100;
  v.v0_mps = skywalker ? 14.0 : 18.0;
  v.omega_max_rps = (skywalker ? 23.2 : 18.0) * models::kDegToRad;
  return v;
}

namespace {

TargetPrior ThesisEmitter(const Vec4& mean) {
  TargetPrior t;
  t.sensor = Sensor::kRssi;
  t.mean = mean;
  t.cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  return t;
}

}  // namespace

Scenario UtilityCheckScenario(uint64_t seed, int steps, double dt_s) {
  Rng rng(Rng::Derive(seed, 31));
  Scenario s;
  s.comm = Comm::kDirect;
  s.steps = steps;
  s.dt_s = dt_s;
  for (int j = 0; j < 3; ++j) {
    const double r = 300 * std::sqrt(rng.Uniform()), a = rng.Uniform(-M_PI, M_PI);
    const double ex = r * std::cos(a) + 50 * rng.Normal(), ey = r * std::sin(a) + 50 * rng.Normal();
    s.targets.push_back(ThesisEmitter(Vec4(ex, ey, models::kKappaTruth, models::kAlphaTruth)));
  }
  for (int n = 0; n < 3; ++n) {
    const double r = rng.Uniform(420, 600), a = rng.Uniform(-M_PI, M_PI);
    s.vehicles.push_back(
        ExperimentAircraft(n, r * std::cos(a), r * std::sin(a), rng.Uniform(-M_PI, M_PI)));
  }
  return s;
}

Scenario HierarchyScenario(uint64_t seed, Comm comm, int steps) {
  Rng rng(Rng::Derive(seed, 32));
  Scenario s;
  s.comm = comm;
  s.steps = steps;
  s.dt_s = 1.0;
  s.bearing_sensor_sigma_m = 5.0;
  const Vec4 truth[3] = {Vec4(250, 250, 0, 0), Vec4(-350, -100, 2.5, 3.0),
                         Vec4(100, -400, -3.0, 1.5)};
  for (const Vec4& x : truth) {
    TargetPrior t;
    t.sensor = Sensor::kBearing;
    t.mean = x;
    t.cov = Vec4(40 * 40, 40 * 40, 0.5 * 0.5, 0.5 * 0.5).asDiagonal();
    s.targets.push_back(t);
  }
  for (int n = 0; n < 3; ++n)
    s.vehicles.push_back(ExperimentAircraft(n, rng.Uniform(-700, 700), rng.Uniform(-700, 700),
                                            rng.Uniform(-M_PI, M_PI)));
  return s;
}

Scenario RelayChainScenario(uint64_t seed, int steps) {
  Rng rng(Rng::Derive(seed, 33));
  Scenario s;
  s.comm = Comm::kMultihop;
  s.steps = steps;
  s.dt_s = 1.0;
  s.targets.push_back(ThesisEmitter(
      Vec4(1750 + 30 * rng.Normal(), 30 * rng.Normal(), models::kKappaTruth, models::kAlphaTruth)));
  for (int n = 0; n < 4; ++n)
    s.vehicles.push_back(ExperimentAircraft(n, 350 + 400 * n + rng.Uniform(-100, 100),
                                            rng.Uniform(-150, 150), rng.Uniform(-M_PI, M_PI)));
  return s;
}

Scenario OptimizerScenario(uint64_t seed, std::vector<double>* fixed) {
  Rng rng(Rng::Derive(seed, 34));
  Scenario s;
  s.comm = Comm::kMultihop;
  s.steps = 10;
  s.dt_s = 1.0;
  s.measurements_per_step = 5;
  for (int n = 0; n < 2; ++n) {
    const double r = rng.Uniform(200, 700), a = rng.Uniform(-M_PI, M_PI);
    s.vehicles.push_back(
        ExperimentAircraft(n, r * std::cos(a), r * std::sin(a), rng.Uniform(-M_PI, M_PI)));
  }
  for (int j = 0; j < 3; ++j)
    s.targets.push_back(ThesisEmitter(Vec4(rng.Uniform(-900, 900), rng.Uniform(-900, 900),
                                           models::kKappaTruth, models::kAlphaTruth)));
  fixed->assign(s.steps, 0.0);
  for (double& u : *fixed) u = rng.Uniform(-1, 1) * s.vehicles[0].omega_max_rps;
  return s;
}

}  // namespace meshsense::planning
