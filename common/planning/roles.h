#pragma once
/// Communication-aware planning beyond the horizon (docs/planner.md, "Roles"): a coarse,
/// long-horizon stage that decides where each aircraft should be once the 10 s horizon no longer
/// sees far enough. Each target is given a share of the team: one or more sensors near it and a
/// relay chain back to the base. A share is worth what its measurements tell about the target
/// times the probability that the chain delivers them to the base (plus a little for what arrives
/// later by backfill), so an aircraft whose own measurements would be worth little is worth most
/// as a relay. The allocation that maximises the team's value is found exactly (dynamic
/// programming over targets), the aircraft take the slots they reach with the least total
/// distance (the Hungarian algorithm), and the 10 s
/// optimiser is pulled towards that slot (Scenario::goals). Every aircraft computes the same
/// formation from what all hold alike, so roles emerge without being assigned by anyone.

#include <vector>

#include <Eigen/Core>

#include "common/models/link.h"
#include "common/planning/scenario.h"

namespace meshsense::planning {

enum class Role { kSensor, kRelay };

struct RoleOptions {
  /// Sensing point: the target's mean moved this far towards the base [m]; the chain of relays
  /// ends there (the first sensor's slot is the target itself, where its orbit sees all sides).
  double standoff_m = 150.0;
  /// Information value of a target: ln(1 + sigma^2 / sigma_ref^2), sigma its position standard
  /// deviation: a vague target is worth much, a localised one little.
  double sigma_ref_m = 20.0;
  /// Value of a measurement that reaches the base only later (backfill), relative to a live one.
  double late_value = 0.02;
  /// Each further sensor at the same target adds this fraction of the previous one's value.
  double extra_sensor_gain = 0.5;
  /// Hysteresis: the previous allocation is kept unless the best is worth more than
  /// (1 + keep_margin) times it.
  double keep_margin = 0.15;
  /// Hysteresis of the slot assignment: an aircraft's previous slot counts this much nearer [m].
  double keep_slot_m = 300.0;
  /// How strongly the 10 s optimiser is drawn to the slot [nats per km of the plan's end from it]:
  /// gently for a sensor (its own measurements decide where it flies near the target), firmly
  /// for a relay, whose value to the others the 10 s utility of the aircraft before them cannot
  /// see.
  double sensor_pull_nats_per_km = 0.05;
  double relay_pull_nats_per_km = 1.0;

  double PullFor(Role r) const;
};

/// One aircraft's part in a formation.
struct RoleSlot {
  int target = -1;  ///< index into the targets
  Role role = Role::kSensor;
  int relay_index = 0;  ///< relays: 1 nearest the base
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
};

struct Formation {
  std::vector<int> sensors;       ///< per target
  std::vector<int> relays;        ///< per target
  double value = 0;               ///< sum over targets of value x (delivery + late_value)
  std::vector<double> delivery;   ///< per target: the chain's delivery probability
  std::vector<RoleSlot> vehicle;  ///< per vehicle, indexed like the input positions

  bool Empty() const { return vehicle.empty(); }
};

/// The information value of a target (see RoleOptions::sigma_ref_m).
double TargetValue(const TargetPrior& t, const RoleOptions& o);

/// Delivery probability of a chain from a point `distance_m` from the base over `relays` evenly
/// spaced relays (relays + 1 hops), the aircraft at `z_m`, the base at `base_z_m`.
double ChainDelivery(const models::LinkModel& link, double distance_m, int relays, double z_m,
                     double base_z_m);

/// The assignment of rows to columns (rows <= columns) of least total cost: result[row] = column.
std::vector<int> MinCostAssignment(const std::vector<std::vector<double>>& cost);

/// The formation of `vehicles` (their current positions, any order) for `targets`. `previous`
/// (may be null) is the last formation, kept unless the best beats it by keep_margin. Empty when
/// there are no vehicles or no targets.
Formation AssignRoles(const Vec3& base, const models::LinkModel& link,
                      const std::vector<Vec3>& vehicles, const std::vector<TargetPrior>& targets,
                      const RoleOptions& o, const Formation* previous = nullptr);

}  // namespace meshsense::planning
