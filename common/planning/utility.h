#pragma once
/// Modified mutual information (thesis Problem 2, eq. 2.12 with R~^-1 = beta R^-1; docs/models.md
/// "Information utility") of candidate trajectories, for RSSI emitters and bearings-only targets,
/// with perfect, direct or multi-hop communication.
///
/// Timing: vehicle n starts at s_0^n and measures every target at the end of each step,
/// s_t^n = f(s_{t-1}^n, u_t^n), t = 1..T; beta_t^n is the best-route delivery probability from
/// every listed vehicle's position at step t (routes relay through any listed vehicle; base at
/// Scenario::base). One filter per target, linearised at the open-loop mean mu_t:
///   J = sum_targets sum_t 1/2 (log det M_t^+ - log det M_t^-),
///   M_t^+ = M_t^- + sum_n beta_t^n H^T R^-1 H.
///
/// The fast evaluator runs the filter in covariance form and applies the vehicles' measurements of
/// a step one at a time: the scalar innovation variances d_n are the LDL^T (Cholesky) factors of
/// the step's innovation covariance, so log det M^+ - log det M^- = sum_n log(1 + beta_n h_n P
/// h_n^T) exactly (matrix determinant lemma), without inverting a matrix. ReferenceUtility() is the
/// literal information-form computation with Cholesky log-determinants; tests hold the two equal.

#include <string>
#include <vector>

#include "common/models/link.h"
#include "common/planning/scenario.h"

namespace meshsense::planning {

/// A breakdown of the utility of one set of plans.
struct UtilityDetails {
  double utility = 0;
  std::vector<double> per_target;
  std::vector<std::vector<double>> beta;  ///< [listed vehicle][step t-1]
  std::vector<std::vector<int>> hops;     ///< hops on the best route, -1 when unreachable
};

/// Incremental evaluator over a list of vehicles (priority order). Planners set the fixed
/// vehicles' plans once (SetPlan caches their positions, Jacobian rows and mutual links) and then
/// score many candidates for one vehicle with EvaluateCandidate, which allocates nothing.
class UtilityEvaluator {
 public:
  UtilityEvaluator() = default;

  /// Prepares for the vehicles `listed` (indices into s.vehicles in priority order; empty: all),
  /// each flying straight. Returns "" or why the scenario cannot be evaluated (see Validate).
  std::string Init(const Scenario& s, const std::vector<int>& listed = {});

  int slots() const { return n_; }
  int steps() const { return steps_; }
  const Scenario& scenario() const { return s_; }
  /// The index into scenario().vehicles of slot k.
  int vehicle(int k) const { return listed_[k]; }
  const double* plan(int k) const { return &plans_[k * kMaxSteps]; }

  /// Sets slot k's turn rates u[0..steps-1] (not clamped).
  void SetPlan(int k, const double* u);
  /// Sets every slot's plan from a plan indexed like scenario().vehicles.
  void SetPlans(const Plan& by_vehicle);

  /// J of the current plans.
  double Evaluate();
  /// J with slot k flying u instead of its current plan; the other slots keep theirs.
  double EvaluateCandidate(int k, const double* u);
  /// The current plans' utility per target, delivery probabilities and route lengths.
  UtilityDetails Details();

  /// Position of slot k at the end of step t+1 (t = 0..steps-1) under the current plan.
  const Vec3& position(int k, int t) const { return pos_[k * kMaxSteps + t]; }
  /// Position at the end of step t+1 of the last candidate passed to EvaluateCandidate.
  const Vec3& candidate_position(int t) const { return cand_pos_[t]; }

 private:
  // rows[(t * 4 + c) * lanes_ + j]: component c of target j's row at step t (see rows_), for the
  // steps t >= t0 (and, given beta, only those where beta[t][k] > 0: the others are not read).
  void ComputeRows(int k, const Vec3* pos, double* rows, int t0 = 0,
                   const double* beta = nullptr) const;
  void ComputeFixedLinks();  // all pairs, current plans
  void ComputeBetas(int cand, const Vec3* cand_pos, double* beta, int* via = nullptr) const;
  // The filters, from the priors or (start) from a recorded state just before the candidate's
  // measurement at step t0; record: where to copy that state at every step (see Snapshot).
  double RunFilters(int cand, const double* cand_rows, const double* beta, double* per_target,
                    int t0 = 0, const double* start = nullptr, double* record = nullptr) const;

  Scenario s_;
  std::vector<int> listed_;
  int n_ = 0;
  int steps_ = 0;
  int targets_ = 0;
  double max_range_ = 0;
  std::vector<double> plans_;  // [k][t]
  std::vector<Vec3> pos_;      // [k][t]
  // The filters run on groups of targets side by side (docs/planning.md, "Scale"): targets are
  // padded to lanes_ (a multiple of the group width) with copies of target 0, and the rows and
  // prior covariances are stored component-major so that one load gives a group's values.
  int lanes_ = 0;
  std::vector<double> rows_;      // [k][t][c][j]: H / sigma * sqrt(measurements per step)
  std::vector<double> prior_;     // [e][j]: P_0 entry e = col * 4 + row
  std::vector<char> cv_;          // [j]: constant-velocity (bearing) target
  std::vector<char> rssi_;        // [j]: RSSI emitter
  std::vector<double> emitters_;  // [x, y, k_pos][j] of the RSSI emitters (ComputeRows)
  std::vector<char> group_cv_;    // [group]: 0 no, 1 some, 2 all constant-velocity targets
  std::vector<Vec4> means_;       // [j][t]
  std::vector<double> links_;     // [t][a][b], node 0 = base, node k+1 = slot k
  std::vector<double> beta_;      // [t][k] for the current plans
  // Scratch for candidates (sized once in Init).
  std::vector<Vec3> cand_pos_;
  std::vector<double> cand_rows_;  // [t][c][j]
  std::vector<double> cand_beta_;
  bool dirty_ = true;  // beta_ needs recomputing
  // Candidates of one slot that fly their first L steps exactly as a recorded candidate did (the
  // polish's one-coordinate probes, docs/planning.md "Scale") resume the filters from its state:
  // every input of a step (the candidate's rows, all delivery probabilities) depends only on the
  // positions at that step and the fixed plans, so the state just before the candidate's
  // measurement at step L is the recorded one when the earlier slots' delivery probabilities at
  // L are too (at step 0 that needs no shared step), and at step L - 1 always. A candidate
  // sharing no step with any snapshot is recorded in the one used least recently (four: the GA's
  // children often share their first steps with a recent candidate). SetPlan invalidates them.
  struct Snapshot {
    int slot = -1;
    unsigned long long version = 0;
    unsigned long long used = 0;
    std::vector<Vec3> pos;       // [t]
    std::vector<double> beta;    // [t][k]
    std::vector<double> states;  // [t][state]: just before the candidate's measurement at t
  };
  Snapshot snaps_[4];
  unsigned long long version_ = 0;  // of the fixed plans
  unsigned long long stamp_ = 0;
  // Multi-hop candidates: routes of the other slots avoiding slot others_cand_, and their
  // all-pairs best relay products, so a candidate's routes cost O(N^2) per step.
  void PrepareOthers(int cand);
  std::vector<double> others_beta_;  // [t][k]
  std::vector<double> others_apsp_;  // [t][a][b], slots only
  int others_cand_ = -1;
  bool others_dirty_ = true;
};

/// Convenience: J of a plan (indexed like s.vehicles) over all vehicles; details if asked.
/// Returns NaN and sets *error if the scenario or plan is invalid.
double EvaluatePlan(const Scenario& s, const Plan& plan, UtilityDetails* details = nullptr,
                    std::string* error = nullptr);

/// The literal information-form computation of docs/models.md (M^- by inversion of the predicted
/// covariance, log det by Cholesky of M^+ and M^-, routes by RouteSolver::Solve): slow, for tests.
double ReferenceUtility(const Scenario& s, const Plan& plan,
                        std::vector<double>* per_target = nullptr);

/// For tests: true runs the evaluators' filters with the kernel built for the baseline instruction
/// set instead of the widest the CPU supports (AVX-512 or AVX2 on x86-64). The kernels perform the
/// same floating-point operations, so the utilities are bit-identical either way.
void UseGenericFilterKernel(bool on);

/// Delivery probabilities beta_t^n of the listed vehicles at the given positions
/// (positions[k], k = 0..count-1), per the scenario's communication model.
void DeliveryProbabilities(const Scenario& s, const Vec3* positions, int count, double* beta,
                           int* hops = nullptr);

}  // namespace meshsense::planning
