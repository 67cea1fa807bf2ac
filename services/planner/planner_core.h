#pragma once
// The per-vehicle planner of a distributed hierarchy (thesis ch. 3.1.1, docs/architecture.md
// "Timing"): the epoch protocol and the scenario it plans, free of DDS so it is tested in-process.
//
// Epoch k starts at t_k = k * epoch_s (clock time, ns since the Unix epoch) and covers
// [t_k, t_k + steps * step_s]. Planning for epoch k opens at t_k - lead_s. The vehicle at priority
// position p (0 = first) plans as soon as it holds the epoch-k plans of every vehicle before it,
// or at its deadline t_k - lead_s + (p + 1) * slot_s with the latest plans it has: a missing plan
// is extrapolated from that vehicle's last plan (shifted in time, padded with straight flight),
// else the vehicle is assumed straight and level from its last VehicleState. Every plan starts at
// the predicted state at t_k, so planning latency never bends the flown path.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/models/link.h"
#include "common/models/unicycle.h"
#include "common/planning/ga.h"
#include "common/planning/roles.h"
#include "common/planning/scenario.h"
#include "common/util/config.h"

namespace meshsense::planner {

struct PlannerConfig {
  uint32_t vehicle_id = 1;
  /// Vehicle ids in priority order (the "given" order), or empty with auto_order.
  std::vector<uint32_t> priority;
  bool auto_order = false;
  double epoch_s = 5.0;
  double step_s = 1.0;
  int steps = 10;
  double lead_s = 4.0;
  double slot_s = 0.8;
  planning::Comm comm = planning::Comm::kMultihop;
  models::LinkModel link_prior = models::LinkModel::Thesis();
  Eigen::Vector3d base = Eigen::Vector3d(0, 0, 2);
  double rssi_sigma_db = 2.9;
  /// The receivers hear an emitter within this range (0: everywhere). With it, a vehicle with
  /// nothing in earshot heads for the nearest target (planning::GaOptions::approach_weight).
  double listen_radius_m = 800.0;
  /// Planning radius = listen_radius_m - this many sigmas of the least certain target position.
  double listen_margin_sigmas = 1.0;
  double measurements_per_step = 5.0;  ///< beacons per second x step
  planning::GaOptions ga;              ///< max_seconds is a wall-clock budget
  models::Airframe airframe = models::Airframe::Tempest();
  double altitude_m = 100.0;
  /// A higher-priority vehicle's state older than this is not used [s].
  double state_timeout_s = 30.0;
  /// Prefer the batch estimate when it is no older than the UKF's by more than this [s].
  double batch_preference_s = 10.0;
  /// A target's formation value takes the less certain of its UKF and batch estimates, except one
  /// older than the other by more than this [clock s]: a stale estimate's covariance is no
  /// longer the target's.
  double value_staleness_s = 60.0;
  /// Where to look before the fusion center has an estimate: priors of expected emitters (the
  /// mission's search area). An emitter's prior is dropped once an estimate of its id arrives.
  struct SearchPrior {
    uint32_t emitter_id = 0;
    planning::TargetPrior prior;
  };
  std::vector<SearchPrior> search;
  /// Beyond the horizon: each aircraft heads for its slot of the team's formation (sensor or
  /// relay, planning/roles.h) instead of the nearest unknown target. Off: the search pull alone.
  bool roles = true;
  planning::RoleOptions role_options;
};

/// The `search:` list of a `planner:` section (docs/planner.md): one prior per expected emitter.
std::vector<PlannerConfig::SearchPrior> SearchPriorsFrom(const Config& planner_section);

/// A vehicle's observed state (from VehicleState).
struct Observed {
  int64_t stamp_ns = 0;
  models::Pose2 pose;
  double z_m = 100;
  double speed_mps = 18;
};

/// A plan as exchanged on the Plan topic.
struct PlanRecord {
  uint32_t vehicle_id = 0;
  uint32_t epoch = 0;
  int64_t start_ns = 0;
  double dt_s = 1.0;
  models::Pose2 start;
  double speed_mps = 18;
  double altitude_m = 100;
  double omega_max_rps = 0.314;
  std::vector<double> turn_rates;
  std::vector<models::Pose2> predicted;  ///< end of each step
  double utility = 0;
  double planning_time_s = 0;
  uint32_t evaluations = 0;
  uint32_t priority = 0;
  bool extrapolated = false;  ///< planned with extrapolated or missing higher-priority plans
  bool relay = false;         ///< this vehicle's formation role is a relay (planning/roles.h)
  /// The team's formation this plan was made in (vehicle id, slot; target indices are not kept)
  /// and its allocation per target (sensors, relays, ...), for the aircraft after this one.
  struct FormationEntry {
    uint32_t vehicle_id = 0;
    planning::RoleSlot slot;
  };
  std::vector<FormationEntry> formation;
  std::vector<int> shares;
};

struct EstimateRecord {
  int64_t stamp_ns = 0;
  bool batch = false;
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  Eigen::Matrix4d cov = Eigen::Matrix4d::Identity();
};

/// Where the pose of a plan-following vehicle is at time t: from a plan's start (or from an
/// observed pose at `from_ns`), flying the plan's turn rates, straight after it ends.
models::Pose2 PoseAt(const PlanRecord& plan, int64_t t_ns);
models::Pose2 PoseAt(const PlanRecord& plan, const models::Pose2& from, int64_t from_ns,
                     int64_t t_ns, double speed_mps);
/// The turn rates of `plan` over [t_ns, t_ns + steps * dt] (shifted, padded with 0).
std::vector<double> ShiftedRates(const PlanRecord& plan, int64_t t_ns, int steps, double dt_s);

class PlannerCore {
 public:
  explicit PlannerCore(PlannerConfig config);

  void OnVehicleState(uint32_t vehicle_id, const Observed& state);
  void OnPlan(const PlanRecord& plan);
  void OnEstimate(uint32_t emitter_id, const EstimateRecord& e);
  void OnLinkModel(const models::LinkModel& link) { link_ = link; }

  /// Clock time of epoch k's start.
  int64_t EpochStartNs(uint32_t k) const;
  /// The epoch whose planning window is open at now_ns.
  uint32_t EpochFor(int64_t now_ns) const;

  /// What Tick decided.
  struct Decision {
    bool plan = false;  ///< a plan was made (in `result`)
    uint32_t epoch = 0;
    std::string why;  ///< "all plans held", "deadline", ...
    int missing = 0;  ///< higher-priority plans extrapolated or absent
    PlanRecord result;
    /// This vehicle's slot in the team's formation (target < 0: roles off or no target).
    planning::RoleSlot role;
    int team = 0;          ///< vehicles in the formation
    bool adopted = false;  ///< the formation came with a higher-priority aircraft's plan
  };
  /// Call often (every 100 ms of clock time at least); plans when the protocol says so.
  /// `wall_budget_s` caps the optimiser's wall time this epoch (0: evaluations only,
  /// deterministic).
  Decision Tick(int64_t now_ns, double wall_budget_s = 0.0);

  /// Turn rates that head for the nearest target (the transit plan).
  std::vector<double> PursuitRates(const planning::Scenario& s, int me) const;
  /// The priority order for epoch k (vehicle ids) and this vehicle's position in it (-1: absent).
  std::vector<uint32_t> Order(uint32_t k) const;
  int Position(const std::vector<uint32_t>& order) const;
  /// The scenario this vehicle would plan for epoch k now (for tests and diagnostics).
  /// `ids` (may be null) receives the vehicle id of each of the scenario's vehicles, `me_index`
  /// (may be null) this vehicle's index among them. With roles the aircraft after this one in the
  /// order are included too (as anticipated, after this vehicle); `missing` counts only the ones
  /// before it.
  bool BuildScenario(uint32_t k, planning::Scenario* s, planning::Plan* start, int* missing,
                     std::string* error, std::vector<uint32_t>* ids = nullptr,
                     int* me_index = nullptr, std::vector<uint32_t>* target_ids = nullptr) const;
  /// The targets as the formation values them: a target counts as localised only when both the
  /// live and the batch estimate say so (the larger position covariance of the two), since a
  /// batch solve over one arc of measurements can be confidently wrong.
  std::vector<planning::TargetPrior> ValueTargets(const planning::Scenario& s,
                                                  const std::vector<uint32_t>& target_ids) const;
  /// The formation carried by the newest plan (epoch >= k - 2) of an aircraft before position p
  /// in `order`, the highest priority among equally new ones; false when none carries one.
  bool AdoptFormation(uint32_t k, const std::vector<uint32_t>& order, int p,
                      std::map<uint32_t, planning::RoleSlot>* roles,
                      planning::Formation* formation) const;
  /// The team's formation for epoch k over `targets` (planning::AssignRoles on the positions
  /// every aircraft holds alike, see Order), keyed by vehicle id; `previous` for hysteresis.
  std::map<uint32_t, planning::RoleSlot> Roles(uint32_t k,
                                               const std::vector<planning::TargetPrior>& targets,
                                               planning::Formation* formation) const;

  /// Steps of epoch k that vehicle v's latest plan covers (all when it is its epoch-k plan).
  int CoveredSteps(uint32_t v, uint32_t k) const;
  /// Replaces rates[covered..] of scenario vehicle i by the pursuit of `goal`.
  void ExtrapolateTowards(const planning::Scenario& s, int i, int covered,
                          const Eigen::Vector2d& goal, std::vector<double>* rates) const;

  const std::map<uint32_t, PlanRecord>& plans() const { return plans_; }
  /// Emitters with an estimate held (at most 64).
  size_t emitters_tracked() const { return estimates_.size(); }
  bool tracks_emitter(uint32_t id) const { return estimates_.count(id) > 0; }
  /// The stamp of the newest estimate held, of any emitter and estimator (0: none).
  int64_t newest_estimate_ns() const;
  uint32_t last_planned_epoch() const { return last_planned_; }

 private:
  std::optional<PlanRecord> LatestPlan(uint32_t vehicle) const;
  /// Where vehicle v is for the purposes every aircraft must agree on at epoch k (the start of
  /// its epoch k-1 plan, else its plan or state extrapolated); false when nothing is known.
  bool CommonPosition(uint32_t v, uint32_t k, double* x, double* y) const;
  bool StartOf(uint32_t vehicle, uint32_t k, models::Pose2* pose, double* speed, double* z,
               double* omega, std::vector<double>* rates, bool* extrapolated) const;

  PlannerConfig c_;
  models::LinkModel link_;
  std::map<uint32_t, Observed> states_;
  std::map<uint32_t, PlanRecord> plans_;  // latest plan per vehicle (highest epoch)
  std::map<uint32_t, std::map<bool, EstimateRecord>> estimates_;
  static constexpr size_t kMaxEmitters = 64;  // emitters tracked (the oldest is forgotten)
  uint32_t last_planned_ = 0;
  planning::Formation formation_;  // the last epoch's, for hysteresis
};

}  // namespace meshsense::planner
