#include "common/lab/loop_experiments.h"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "common/estimation/random.h"
#include "common/estimation/simulate.h"
#include "common/lab/planning_experiments.h"
#include "common/models/rssi.h"
#include "common/planning/rng.h"

namespace meshsense::planning {

namespace {

// Irregular waypoints around `center` (the estimation simulator's pattern, as a turn-rate law).
std::function<double(double, const models::Pose2&)> WaypointLaw(const Eigen::Vector2d& center,
                                                                double omega_max, uint64_t seed) {
  struct State {
    estimation::Rng rng;
    Eigen::Vector2d wp;
    double leg_start = 0;
    bool have = false;
  };
  auto st = std::make_shared<State>(State{estimation::Rng(seed), center, 0, false});
  const estimation::WaypointOptions o;  // 50-450 m annulus, 60 m capture, 90 s legs
  return [st, center, omega_max, o](double t, const models::Pose2& pose) {
    auto draw = [&] {
      const double r = std::sqrt(
          st->rng.Uniform(o.min_radius_m * o.min_radius_m, o.max_radius_m * o.max_radius_m));
      const double th = st->rng.Uniform(0, 2 * M_PI);
      st->wp = center + r * Eigen::Vector2d(std::cos(th), std::sin(th));
      st->leg_start = t;
      st->have = true;
    };
    if (!st->have) draw();
    const double d = std::hypot(st->wp[0] - pose.x_m, st->wp[1] - pose.y_m);
    if (d < o.capture_radius_m || t - st->leg_start > o.max_leg_s) draw();
    return estimation::SteerTowards(pose, st->wp, omega_max, o.heading_gain);
  };
}

Vec4 Emitter(double x, double y) { return Vec4(x, y, models::kKappaTruth, models::kAlphaTruth); }

}  // namespace

ClosedLoopConfig PlanningGainConfig(uint64_t seed, bool planned) {
  Rng rng(Rng::Derive(seed, 61));
  ClosedLoopConfig c;
  c.seed = Rng::Derive(seed, 62);
  c.duration_s = 180;
  c.network = Comm::kDirect;
  c.shadow_sigma_db = 4.0;
  c.shadow_distance_m = 50.0;
  Scenario& s = c.planning;
  s.comm = Comm::kDirect;
  s.steps = 10;
  s.dt_s = 1.0;
  s.measurements_per_step = c.beacon_rate_hz * s.dt_s;
  s.listen_radius_m = c.listen_radius_m;
  const double er = 50 * std::sqrt(rng.Uniform()), ea = rng.Uniform(-M_PI, M_PI);
  const Vec4 e = Emitter(er * std::cos(ea), er * std::sin(ea));
  c.emitters = {e};
  const double sx = rng.Uniform() < 0.5 ? -100 : 100, sy = rng.Uniform() < 0.5 ? -100 : 100;
  c.initial_means = {Vec4(e[0] + sx, e[1] + sy, e[2], e[3])};
  const double a = rng.Uniform(-M_PI, M_PI);
  s.vehicles = {
      ExperimentAircraft(0, e[0] + 300 * std::cos(a), e[1] + 300 * std::sin(a), a + M_PI / 2)};
  if (!planned)
    c.scripted = {WaypointLaw(e.head<2>(), s.vehicles[0].omega_max_rps, Rng::Derive(seed, 63))};
  return c;
}

const std::vector<std::string>& CommAwareScenarios() {
  static const std::vector<std::string> names = {"two-uav-far", "two-uav-three-targets",
                                                 "three-uav-two-targets", "four-uav-chain"};
  return names;
}

ClosedLoopConfig CommAwareConfig(const std::string& name, uint64_t seed, bool comm_aware) {
  Rng rng(Rng::Derive(seed, 71));
  ClosedLoopConfig c;
  c.seed = Rng::Derive(seed, 72);
  c.duration_s = 300;
  c.network = Comm::kMultihop;
  Scenario& s = c.planning;
  s.comm = comm_aware ? Comm::kMultihop : Comm::kPerfect;
  s.steps = 10;
  s.dt_s = 1.0;
  s.measurements_per_step = c.beacon_rate_hz * s.dt_s;
  s.listen_radius_m = c.listen_radius_m;
  c.planner.ordering = Ordering::kAuto;
  auto jitter = [&](double x, double y, double r) {
    return Emitter(x + rng.Uniform(-r, r), y + rng.Uniform(-r, r));
  };
  int vehicles = 0;
  if (name == "two-uav-far") {  // Fig. 6.14: one emitter beyond one hop
    c.emitters = {jitter(850, 150, 50)};
    vehicles = 2;
  } else if (name == "two-uav-three-targets") {  // Fig. 6.17: one near, two far
    c.emitters = {jitter(850, 450, 50), jitter(700, -550, 50), jitter(300, 250, 50)};
    vehicles = 2;
  } else if (name == "three-uav-two-targets") {  // Fig. 6.19: two far targets
    c.emitters = {jitter(900, 300, 50), jitter(750, -600, 50)};
    vehicles = 3;
  } else if (name == "four-uav-chain") {  // Fig. 6.21: one emitter three hops out
    c.emitters = {jitter(1400, 200, 50)};
    vehicles = 4;
  } else {
    throw std::invalid_argument("unknown comm-aware scenario '" + name + "'");
  }
  for (const Vec4& e : c.emitters) {
    const double a = rng.Uniform(-M_PI, M_PI);
    c.initial_means.push_back(Vec4(e[0] + 100 * std::cos(a) * std::sqrt(2.0),
                                   e[1] + 100 * std::sin(a) * std::sqrt(2.0), e[2], e[3]));
  }
  for (int n = 0; n < vehicles; ++n) {
    const double r = rng.Uniform(50, 200), a = rng.Uniform(-M_PI, M_PI);
    s.vehicles.push_back(
        ExperimentAircraft(n, r * std::cos(a), r * std::sin(a), rng.Uniform(-M_PI, M_PI)));
  }
  return c;
}

}  // namespace meshsense::planning
