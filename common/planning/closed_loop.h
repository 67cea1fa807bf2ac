#pragma once
/// Receding-horizon closed loop in one process (thesis ch. 6): every `execute_steps` planning steps
/// the vehicles plan `planning.steps` ahead (hierarchical, GA) from the base's fused estimates,
/// then fly the first `execute_steps` of the plan. Meanwhile each emitter beacons at a fixed rate;
/// every vehicle within the listening radius measures it (Gaussian RSSI noise) and sends the
/// measurements of each beacon period in one packet, delivered with the probability of its best
/// route to the base at that instant (the simulated network's link model), drawn at random. The
/// base runs one UKF per emitter (common/estimation) on what arrives, and a second UKF per emitter
/// on everything that was measured, for the information-lost comparison.
///
/// Frames and units as in scenario.h; time [s] from the start of the run.

#include <cstdint>
#include <functional>
#include <vector>

#include "common/estimation/estimator.h"
#include "common/estimation/unscented.h"
#include "common/planning/planner.h"
#include "common/planning/roles.h"
#include "common/planning/scenario.h"

namespace meshsense::planning {

struct ClosedLoopConfig {
  /// The planning problem of every epoch: comm model and link the planner assumes, base,
  /// dt, horizon, sigma, measurements_per_step; `vehicles` are the start states. Targets are
  /// filled in from the base's estimates each epoch; Q is the estimator's process noise scaled to
  /// one planning step.
  Scenario planning;
  PlannerOptions planner;
  int execute_steps = 5;  ///< fly 5 s of each 10 s plan, then replan
  /// The simulated network (what really happens to packets).
  Comm network = Comm::kMultihop;
  models::LinkModel network_link = models::LinkModel::Thesis();
  double duration_s = 180.0;
  double beacon_rate_hz = 5.0;
  double listen_radius_m = 800.0;
  double sigma_db = 2.9;  ///< truth noise, white
  /// Optional spatially correlated log-normal shadowing on top of the white noise (Gudmundson's
  /// model): per vehicle-emitter pair an AR(1) term of standard deviation shadow_sigma_db whose
  /// correlation decays as exp(-d / shadow_distance_m) with the distance d the vehicle flew.
  /// 0 (docs/models.md's Gaussian channel) by default.
  double shadow_sigma_db = 0.0;
  double shadow_distance_m = 50.0;
  std::vector<Vec4> emitters;       ///< truth [x, y, kappa, alpha]
  std::vector<Vec4> initial_means;  ///< the base's initial estimates
  Mat4 initial_cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  /// The base's filter: the thesis tuning (Q, R; P0 = initial_cov) and sigma-point weights.
  estimation::RssiTuning tuning = estimation::RssiTuning::Thesis();
  estimation::UkfParams ukf = estimation::UkfParams::Default();
  /// The base's filter per emitter: a single UKF (the thesis's) or the fusion service's default,
  /// the Gaussian-sum UKF started from N(initial mean, initial_cov) split into components
  /// (RssiGaussianSumUkf::InitializeGaussian).
  bool gaussian_sum = false;
  /// Vehicles flying a scripted turn-rate law instead of the planner (the unplanned flights):
  /// scripted[n](t, pose) -> turn rate, or empty for a planned vehicle. Empty vector: all planned.
  std::vector<std::function<double(double, const models::Pose2&)>> scripted;
  /// Beyond the horizon (planning/roles.h, the live planner's rule): every epoch the team's
  /// formation of sensors and relays is assigned and each vehicle's plan end is pulled towards its
  /// slot (RoleOptions::PullFor). Off: the optimiser's own approach pull (planner.ga).
  bool roles = false;
  RoleOptions role_options;
  uint64_t seed = 1;
  /// Called after every planning epoch with the time, the epoch's problem and its plan.
  std::function<void(double, const Scenario&, const PlanResult&)> on_epoch;
};

struct ClosedLoopResult {
  std::vector<double> t_s;                   ///< samples every planning step (t = 0 included)
  std::vector<std::vector<double>> error_m;  ///< [emitter][sample] fused position error
  std::vector<std::vector<double>> sigma_m;  ///< [emitter][sample] sqrt(trace P_pos)
  std::vector<std::vector<Vec3>> path;       ///< [vehicle][sample]
  std::vector<std::vector<double>> beta;     ///< [vehicle][sample] best-route delivery prob.
  std::vector<std::vector<int>> hops;        ///< [vehicle][sample] hops on it (-1: none)
  std::vector<double> final_error_m;         ///< per emitter
  std::vector<double> rms_error_m;           ///< per emitter, over the whole run
  /// 1/2 log det(P_0) / det(P_end) summed over emitters: for the base's filter (what was
  /// delivered) and for the filter that saw every measurement.
  double delivered_mi = 0;
  double all_mi = 0;
  int64_t produced = 0;   ///< measurements taken
  int64_t delivered = 0;  ///< measurements that reached the base
  std::vector<int64_t> produced_by_vehicle, delivered_by_vehicle;
  int epochs = 0;
  int64_t planner_evaluations = 0;
  int64_t filter_errors = 0;  ///< UKF updates refused (numerical failure)

  double delivery_ratio() const { return produced ? static_cast<double>(delivered) / produced : 0; }
  /// RMS of the position error over samples with t <= t_max, averaged over emitters.
  double RmsUntil(double t_max) const;
  /// Mean over emitters of the error at the last sample with t <= t_max.
  double ErrorAt(double t_max) const;
};

/// Runs the loop; deterministic for config.seed. Returns an empty result if the planning scenario
/// (with the initial estimates) is invalid.
ClosedLoopResult RunClosedLoop(const ClosedLoopConfig& config);

}  // namespace meshsense::planning
