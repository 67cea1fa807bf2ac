#pragma once
/// Planners over the modified mutual information (thesis ch. 3.1.1-3.2): hierarchical
/// (distributed, one pass in a priority order, eq. 3.8), the `auto` ordering policy, best-response
/// refinement, and the centralised (joint) reference used for the ratio J(u^h) / J(u^c).

#include <string>
#include <vector>

#include "common/planning/ga.h"
#include "common/planning/scenario.h"

namespace meshsense::planning {

/// Priority order of the hierarchy: as listed, reversed, or chosen by AutoOrder() followed by
/// best-response refinement.
enum class Ordering { kGiven, kReverse, kAuto };
const char* OrderingName(Ordering o);
bool ParseOrdering(const std::string& name, Ordering* out);

struct PlanResult {
  Plan plan;  ///< indexed like Scenario::vehicles
  double utility = 0;
  std::vector<int> order;  ///< priority order used (empty for the centralised reference)
  int evaluations = 0;
  int rounds = 0;  ///< best-response rounds run
};

class UtilityEvaluator;

/// The per-vehicle optimiser every planner uses: maximises J over the turn rates of slot `slot`
/// of `ev` (the other slots keep their cached plans) within ga.max_evaluations evaluations.
/// Seeds: `first` (e.g. the current plan, may be null), then the thesis's (`prev` shifted by
/// `shift`, straight, hard left, hard right); with ga.guidance_seeds a pursuit-primitive search on
/// up to a third of the budget (see PlanHierarchical) adds its best plans; the GA runs on the rest
/// but ga.polish_fraction, which LocalAscent spends polishing the GA's best at full resolution.
GaResult OptimiseSlot(const Scenario& s, UtilityEvaluator* ev, int slot, const GaOptions& ga,
                      const std::vector<double>* first = nullptr,
                      const std::vector<double>* prev = nullptr, int shift = 0);

/// Where a vehicle with nothing in earshot should head: the predicted means (at step t) of the
/// targets whose position standard deviation exceeds min_sigma_m, or of every target when none
/// does (or min_sigma_m <= 0).
std::vector<Eigen::Vector2d> ApproachGoals(const Scenario& s, double min_sigma_m, int t);

/// Hierarchical planning: order[0] maximises J of itself alone, order[n] maximises J of
/// order[0..n] with the plans of order[0..n-1] fixed (routes may relay through any of them), one
/// pass. `previous` (indexed like s.vehicles, may be null) seeds each GA with the previous plan
/// shifted by `shift` steps. Each vehicle's GA gets `ga` with its seed mixed with the vehicle
/// index.
PlanResult PlanHierarchical(const Scenario& s, const std::vector<int>& order, const GaOptions& ga,
                            const Plan* previous = nullptr, int shift = 0);

/// Hierarchical planning over a finite control set: each vehicle tries every sequence of
/// `normalised` (entries in [-1, 1], scaled by its omega_max) exhaustively. For tests and small
/// discretised problems.
PlanResult PlanHierarchicalDiscrete(const Scenario& s, const std::vector<int>& order,
                                    const std::vector<std::vector<double>>& normalised);

/// Best-response refinement: each vehicle in `order` (empty: as listed) re-plans against all the
/// others' current plans, maximising the full J; a plan is kept only if J rises, so J never
/// falls. Stops after `rounds` rounds or a round that raised J by less than min_gain * J.
PlanResult RefineBestResponse(const Scenario& s, const PlanResult& start, int rounds,
                              const GaOptions& ga, std::vector<int> order = {},
                              double min_gain = 1e-4);

/// The `auto` priority order: nearest to the base first (ties by index). Each vehicle then plans
/// knowing every vehicle between it and the base, so a relay chain is built from the base outwards
/// (Fig. 3.8-3.11: the bad orders start at the far end of the chain).
std::vector<int> AutoOrder(const Scenario& s);

/// The order an Ordering stands for (kAuto: AutoOrder).
std::vector<int> OrderFor(const Scenario& s, Ordering o);

struct PlannerOptions {
  GaOptions ga;  ///< per vehicle and pass
  Ordering ordering = Ordering::kGiven;
  /// Best-response rounds after the hierarchical pass (used by kAuto only).
  int refine_rounds = 2;
  /// kAuto: choose the order greedily (PlanGreedyOrder) rather than nearest-to-base first.
  bool greedy_order = false;
  /// kAuto: orders tried, the nearest-first order and then its rotations (each vehicle leads
  /// once); each pass is refined and the best result kept. 1: nearest-first only; 0: all N.
  int orders_tried = 1;
};

/// Hierarchical planning in a greedy order: in each of N rounds every vehicle not yet placed
/// plans given the plans placed so far, and the one whose plan raises J most is placed (ties to
/// the vehicle nearest the base). N (N + 1) / 2 vehicle optimisations instead of N; the same
/// 1/2 bound for direct communication.
PlanResult PlanGreedyOrder(const Scenario& s, const GaOptions& ga, const Plan* previous = nullptr,
                           int shift = 0);

/// One planning epoch: hierarchical in the chosen order, refined when the ordering is kAuto.
PlanResult PlanEpoch(const Scenario& s, const PlannerOptions& o, const Plan* previous = nullptr,
                     int shift = 0);

/// How the centralised reference is searched (see PlanCentralised).
struct CentralOptions {
  GaOptions ga;                   ///< per vehicle in the coordinate-ascent rounds
  int max_rounds = 8;             ///< best-response rounds per start
  int refine_starts = 2;          ///< how many of the best starts are refined
  int joint_evaluations = 20000;  ///< joint GA over every vehicle's turn rates
  int joint_population = 32;
  int polish_rounds = 2;  ///< best-response rounds after the joint GA
};

/// The centralised reference max J(u^1..u^N): the best of (1) the given starts (e.g. the
/// hierarchical plans of several orders), (2) block-coordinate ascent (best-response rounds to a
/// fixed point) from the best `refine_starts` of them, (3) a joint GA over all vehicles seeded with
/// those, (4) a final polish by best response. It is a lower bound on the true joint optimum and
/// at least the value of every start, so ratios against it are <= 1.
PlanResult PlanCentralised(const Scenario& s, const std::vector<Plan>& starts,
                           const CentralOptions& o);

}  // namespace meshsense::planning
