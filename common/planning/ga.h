#pragma once
/// The genetic algorithm of the thesis (ch. 6.1.1) for turn-rate sequences: a small population
/// seeded with the remainder of the previous plan padded with straight flight, straight, hard
/// left, hard right and uniformly random sequences; each generation keeps the best (elitism) and
/// breeds the rest by tournament selection, crossover and mutation, clamped to |u| <= omega_max.
/// Stops on an evaluation budget or a time budget, whichever comes first. Deterministic for a
/// seed when only the evaluation budget binds.

#include <cstdint>
#include <functional>
#include <vector>

namespace meshsense::planning {

struct GaOptions {
  int population = 16;
  /// Evaluation budget (the thesis: 1000 per vehicle per epoch; our default is 5x that).
  int max_evaluations = 5000;
  /// Wall-clock budget [s]; 0 for none (then the run is deterministic).
  double max_seconds = 0.0;
  int elites = 2;
  int tournament = 3;
  double crossover_prob = 0.9;
  /// Per-gene mutation probability; 0 means 1.5 / genes.
  double mutation_prob = 0.0;
  /// Mutation standard deviation as a fraction of the bound, decaying geometrically from start to
  /// end over the budget.
  double sigma_start = 0.5;
  double sigma_end = 0.01;
  /// Probability that a child also gets a segment of its genes set to one value (a constant
  /// turn, often a bang-bang arc).
  double segment_prob = 0.2;
  /// Steps per gene: the turn rate is held for `block` steps (1: one gene per step).
  int block = 1;
  uint64_t seed = 1;
  /// Used by the planners (planner.h), not by MaximiseGa: also seed with pursuit trajectories
  /// towards the targets, the base and the other vehicles (GuidanceSeeds).
  bool guidance_seeds = true;
  /// Used by the planners: the largest share of the budget the pursuit-primitive search may use;
  /// < 0: by horizon, clamp(steps / 150, 0.1, 1/3) (long horizons have more switch times to try).
  double primitive_fraction = -1.0;
  /// Used by the planners: the share of the budget spent polishing the GA's best plan with
  /// LocalAscent at full time resolution.
  double polish_fraction = 0.5;
  /// Used by the planners when the scenario has a listening radius: the objective is
  /// J - approach_weight * (distance [km] from the vehicle's last planned position to the nearest
  /// target estimate), a tie-break that makes a vehicle with nothing in earshot head for the
  /// targets instead of wandering off. Small enough never to trade against real information.
  double approach_weight = 1e-6;
  /// When > 0, only targets whose position standard deviation exceeds this [m] are approached
  /// (if any is), so a vehicle is drawn towards what is still unknown rather than back to what is
  /// already localised (the mission planner's search behaviour).
  double approach_min_sigma_m = 0.0;
};

struct GaResult {
  std::vector<double> u;  ///< best turn rates, one per step
  double value = 0;
  int evaluations = 0;
  int generations = 0;
  double seconds = 0;
  bool time_budget_hit = false;
};

/// The objective: utility of turn rates u[0..steps-1] (larger is better).
using Objective = std::function<double(const double* u)>;

/// Maximises f over u in [-bound, bound]^steps. `seeds` (each of length steps) enter the first
/// population in order (extra seeds are dropped); random sequences fill the rest.
GaResult MaximiseGa(const Objective& f, int steps, double bound,
                    const std::vector<std::vector<double>>& seeds, const GaOptions& options);

/// Local polish of x0 within [-bound, bound]^dim: projected gradient ascent with forward-difference
/// gradients (dim + 1 evaluations each), Barzilai-Borwein steps and backtracking; stops after
/// `max_evaluations` (<= 0: none), after `max_seconds` (<= 0: none) or when a step no longer
/// improves. Returns the best point and its value
/// (never worse than x0).
GaResult LocalAscent(const Objective& f, int dim, double bound, const std::vector<double>& x0,
                     int max_evaluations, double max_seconds = 0.0);

/// The thesis's seeds: `previous` shifted by `shift` steps and padded with straight flight (when
/// given), then straight, hard left (-bound) and hard right (+bound).
std::vector<std::vector<double>> ThesisSeeds(int steps, double bound,
                                             const std::vector<double>* previous, int shift);

}  // namespace meshsense::planning
