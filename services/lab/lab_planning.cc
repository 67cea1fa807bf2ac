// Chapter 3 and 6 experiments (issue 4): utility-check, hierarchy, ordering, planning-gain,
// comm-aware, optimizers, eval-utility. This file: registration, eval-utility, utility-check.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/lab/planning_experiments.h"
#include "common/planning/full_mi.h"
#include "common/planning/ga.h"
#include "common/planning/rng.h"
#include "common/planning/scenario_json.h"
#include "common/planning/utility.h"
#include "lab.h"

namespace meshsense::lab {

// Defined in lab_planning_hierarchy.cc, lab_planning_loop.cc, lab_planning_optimizers.cc.
void RegisterPlanningHierarchyCommands(CLI::App& app);
void RegisterPlanningLoopCommands(CLI::App& app);
void RegisterPlanningOptimizerCommands(CLI::App& app);

namespace {

using namespace planning;

// ---------------------------------------------------------------------------------------------
// eval-utility --input FILE

nlohmann::json RunEvalUtility(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read '" + path + "'");
  nlohmann::json doc;
  try {
    in >> doc;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("'" + path + "' is not valid JSON: " + e.what());
  }
  return EvalUtilityJson(doc);
}

// ---------------------------------------------------------------------------------------------
// utility-check: Problem 2's optimum scored by Problem 1 (ch. 3.3.1).

struct UtilityCheckFlags {
  int steps = 3;
  double dt_s = 5.0;
  int refine_evaluations = 3000;
  int first_run = 0;  ///< run indices first_run .. first_run + runs - 1
};

// Plans from a normalised joint vector x (N * T entries in [-1, 1]).
Plan Decode(const Scenario& s, const double* x) {
  Plan p = StraightPlan(s);
  for (size_t n = 0; n < p.size(); ++n)
    for (int t = 0; t < s.steps; ++t) p[n][t] = x[n * s.steps + t] * s.vehicles[n].omega_max_rps;
  return p;
}

struct Best {
  std::vector<double> x;
  double value = -1;
};

// The joint GA over normalised inputs, seeded with `seeds`.
Best RefineJoint(const Scenario& s, const std::function<double(const Plan&)>& f,
                 const std::vector<std::vector<double>>& seeds, int evaluations, uint64_t seed) {
  const int dim = static_cast<int>(s.vehicles.size()) * s.steps;
  GaOptions o;
  o.population = 20;
  o.max_evaluations = evaluations;
  o.sigma_start = 0.3;
  o.seed = seed;
  GaResult g = MaximiseGa([&](const double* x) { return f(Decode(s, x)); }, dim, 1.0, seeds, o);
  return {g.u, g.value};
}

nlohmann::json RunUtilityCheck(const CommonFlags& flags, const UtilityCheckFlags& uf) {
  const int nv = 3, T = uf.steps, dim = nv * T;
  if (dim > kMaxFullMiSlots) throw std::invalid_argument("--steps too large for Problem 1");
  // The grid {-1, 0, 1}^(N T) of normalised turn rates, searched exhaustively for both problems.
  int cells = 1;
  for (int i = 0; i < dim; ++i) cells *= 3;
  std::vector<double> ratios, du, gap, j2_ratio;
  double beta_sum = 0;
  int beta_count = 0;
  for (int run = 0; run < flags.runs; ++run) {
    const Scenario s =
        UtilityCheckScenario(Rng::Derive(flags.seed, uf.first_run + run), T, uf.dt_s);
    UtilityEvaluator ev;
    const std::string err = ev.Init(s);
    if (!err.empty()) throw std::runtime_error(err);
    std::vector<double> x(dim);
    std::vector<std::pair<double, int>> j2_grid(cells), j1_grid(cells);
    for (int c = 0; c < cells; ++c) {
      for (int i = 0, k = c; i < dim; ++i, k /= 3) x[i] = (k % 3) - 1.0;
      const Plan p = Decode(s, x.data());
      ev.SetPlans(p);
      j2_grid[c] = {ev.Evaluate(), c};
      j1_grid[c] = {FullMutualInformation(s, p), c};
    }
    auto cell = [&](int c) {
      std::vector<double> v(dim);
      for (int i = 0, k = c; i < dim; ++i, k /= 3) v[i] = (k % 3) - 1.0;
      return v;
    };
    auto top = [&](std::vector<std::pair<double, int>> g) {
      std::partial_sort(g.begin(), g.begin() + 5, g.end(), std::greater<>());
      std::vector<std::vector<double>> seeds;
      for (int i = 0; i < 5; ++i) seeds.push_back(cell(g[i].second));
      return seeds;
    };
    auto j2 = [&](const Plan& p) {
      ev.SetPlans(p);
      return ev.Evaluate();
    };
    auto j1 = [&](const Plan& p) { return FullMutualInformation(s, p); };
    // Problem 2's optimum (grid, then the joint GA from the best cells); Problem 1's likewise,
    // also seeded with Problem 2's optimum so J1* >= J1(u2*).
    const Best u2 = RefineJoint(s, j2, top(j2_grid), uf.refine_evaluations,
                                Rng::Derive(flags.seed, uf.first_run + run, 1));
    auto seeds1 = top(j1_grid);
    seeds1.insert(seeds1.begin(), u2.x);
    const Best u1 = RefineJoint(s, j1, seeds1, uf.refine_evaluations,
                                Rng::Derive(flags.seed, uf.first_run + run, 2));
    const double j1_at_u2 = j1(Decode(s, u2.x.data()));
    const double j1_star = std::max(u1.value, j1_at_u2);
    ratios.push_back(j1_at_u2 / j1_star);
    double d = 0;
    for (int i = 0; i < dim; ++i) d += std::abs(u1.x[i] - u2.x[i]);
    du.push_back(d / dim);
    gap.push_back(u2.value - j1_at_u2);
    j2_ratio.push_back(j2(Decode(s, u1.x.data())) / u2.value);
    UtilityDetails det;
    EvaluatePlan(s, Decode(s, u2.x.data()), &det);
    for (const auto& row : det.beta)
      for (double b : row) beta_sum += b, ++beta_count;
    if ((run + 1) % 10 == 0 || run + 1 == flags.runs) {
      std::ostringstream m;
      m << run + 1 << "/" << flags.runs << " runs, ratio min so far "
        << *std::min_element(ratios.begin(), ratios.end());
      Progress("utility-check", m.str());
    }
  }
  const RatioStats st = SummariseRatios(ratios);
  int ge99 = 0;
  for (double r : ratios) ge99 += r >= 0.99;
  nlohmann::json out;
  out["runs"] = flags.runs;
  out["ratio_min"] = st.min;
  out["ratio_median"] = st.median;
  out["ratio_mean"] = st.mean;
  out["ratios"] = ratios;
  out["frac_ge_0_99"] = static_cast<double>(ge99) / flags.runs;
  out["mean_abs_u_difference"] = Quantile(du, 0.5);  // normalised by omega_max, median over runs
  out["median_j2_minus_j1_at_u2"] = Quantile(gap, 0.5);
  // J2(u1*) / J2(u2*): how much Problem 2 loses at Problem 1's optimum (per run).
  out["j2_ratios"] = j2_ratio;
  out["mean_beta_at_u2"] = beta_count ? beta_sum / beta_count : 0.0;
  out["first_run"] = uf.first_run;
  out["steps"] = T;
  out["dt_s"] = uf.dt_s;
  out["search"] = "grid {-1,0,1}^9 x omega_max exhaustively for both problems, then a joint GA (" +
                  std::to_string(uf.refine_evaluations) + " evaluations) from the best cells";
  return out;
}

}  // namespace

void RegisterPlanningCommands(CLI::App& app) {
  static std::string input;
  CLI::App* eval = AddCommand(app, "eval-utility",
                              "score given trajectories (modified mutual information, JSON input)",
                              1, [](const CommonFlags&) { return RunEvalUtility(input); });
  eval->add_option("--input", input, "scenario and turn rates (JSON, see docs/contracts.md)")
      ->required();

  static UtilityCheckFlags uc;
  CLI::App* check = AddCommand(app, "utility-check",
                               "ch. 3.3.1: Problem 2's optimum scored by Problem 1 (full MI)", 100,
                               [](const CommonFlags& f) { return RunUtilityCheck(f, uc); });
  check->add_option("--steps", uc.steps, "horizon steps (3 in the thesis)")
      ->check(CLI::Range(1, 6));
  check->add_option("--dt", uc.dt_s, "step length [s]")->check(CLI::PositiveNumber);
  check->add_option("--refine-evaluations", uc.refine_evaluations,
                    "joint GA evaluations after the grid search");
  check
      ->add_option("--first-run", uc.first_run,
                   "index of the first run (runs first-run .. first-run + runs - 1 of the seed)")
      ->check(CLI::NonNegativeNumber);

  RegisterPlanningHierarchyCommands(app);
  RegisterPlanningLoopCommands(app);
  RegisterPlanningOptimizerCommands(app);
}

}  // namespace meshsense::lab
