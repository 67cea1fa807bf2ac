// Optimiser comparison (issue 4): our planner's optimiser against pagmo's algorithms (Debian's
// libpagmo-dev) on the same planning utility and the same evaluation budget.
//
// The problem (experiments.h, OptimizerScenario): maximise the modified mutual information over
// the second vehicle's 10 turn rates in a two-aircraft multi-hop epoch. pagmo's populations and
// the thesis-GA ablation start from the same candidates (the thesis's straight / hard left / hard
// right seeds plus random ones); our planner's optimiser starts from the same thesis seeds and its
// own random ones. A score is the best utility among an algorithm's first `budget` evaluations:
// evaluations past the budget are counted but cannot improve it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <stdexcept>

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/bee_colony.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/compass_search.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/algorithms/gwo.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/algorithms/simulated_annealing.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "common/lab/planning_experiments.h"
#include "common/planning/ga.h"
#include "common/planning/planner.h"
#include "common/planning/rng.h"
#include "common/planning/utility.h"
#include "lab.h"

namespace meshsense::lab {

namespace {

using namespace planning;

// The objective shared by every copy pagmo makes of the problem: counts evaluations and keeps the
// best value among the first `budget`.
struct Budgeted {
  UtilityEvaluator* ev = nullptr;
  int slot = 1;
  int steps = 10;
  double bound = 0;
  int budget = 1000;
  int evaluations = 0;
  double best = -std::numeric_limits<double>::infinity();

  double operator()(const double* u) {
    double clamped[kMaxSteps];
    for (int t = 0; t < steps; ++t) clamped[t] = std::clamp(u[t], -bound, bound);
    const double j = ev->EvaluateCandidate(slot, clamped);
    if (evaluations < budget && j > best) best = j;
    ++evaluations;
    return j;
  }
};

struct Udp {
  std::shared_ptr<Budgeted> f;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return {-(*f)(x.data())}; }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(f->steps, -f->bound), pagmo::vector_double(f->steps, f->bound)};
  }
};

struct Score {
  double utility = 0;
  int evaluations = 0;
  double seconds = 0;
};

const std::vector<std::string>& PagmoNames() {
  static const std::vector<std::string> names = {
      "pagmo-sga", "pagmo-de",  "pagmo-pso",  "pagmo-sade", "pagmo-cmaes",
      "pagmo-abc", "pagmo-gwo", "pagmo-xnes", "pagmo-sa",   "pagmo-compass"};
  return names;
}

pagmo::algorithm MakePagmo(const std::string& name, int budget, int pop, unsigned seed) {
  const unsigned gens = static_cast<unsigned>(std::max(1, (budget - pop + pop - 1) / pop));
  if (name == "pagmo-sga")
    return pagmo::algorithm(
        pagmo::sga(gens, .90, 1., 0.02, 1., 2u, "exponential", "polynomial", "tournament", seed));
  if (name == "pagmo-de") return pagmo::algorithm(pagmo::de(gens, 0.8, 0.9, 2u, 0.0, 0.0, seed));
  if (name == "pagmo-pso")
    return pagmo::algorithm(pagmo::pso(gens, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed));
  if (name == "pagmo-sade")
    return pagmo::algorithm(pagmo::sade(gens, 2u, 1u, 0.0, 0.0, false, seed));
  if (name == "pagmo-cmaes")
    return pagmo::algorithm(pagmo::cmaes(gens, -1, -1, -1, -1, 0.3, 0.0, 0.0, false, true, seed));
  if (name == "pagmo-abc")  // employed and onlooker bees: two evaluations per food source
    return pagmo::algorithm(pagmo::bee_colony(std::max(1u, gens / 2), 20u, seed));
  if (name == "pagmo-gwo") return pagmo::algorithm(pagmo::gwo(gens, seed));
  if (name == "pagmo-xnes")
    return pagmo::algorithm(pagmo::xnes(gens, -1, -1, -1, -1, 0.0, 0.0, false, true, seed));
  if (name == "pagmo-sa") {  // evaluations = n_T_adj * n_range_adj * bin_size * dim
    const unsigned bins = static_cast<unsigned>(std::max(1, (budget - pop) / (10 * 10)));
    return pagmo::algorithm(pagmo::simulated_annealing(10., .01, 10u, 1u, bins, 1., seed));
  }
  if (name == "pagmo-compass")
    return pagmo::algorithm(
        pagmo::compass_search(static_cast<unsigned>(budget - pop), .5, 1e-4, .5));
  throw std::invalid_argument("unknown algorithm " + name);
}

struct OptFlags {
  int budget = 1000;
  int population = 10;
  double primitive_fraction = -1;
  double polish_fraction = -1;
  std::string problem = "epoch";
};

nlohmann::json RunOptimizers(const CommonFlags& flags, const OptFlags& of) {
  const int budget = of.budget, population = of.population;
  const int pop = std::max(5, population);
  std::vector<std::string> names = {"meshsense-ga", "meshsense-ga-thesis"};
  for (const auto& n : PagmoNames()) names.push_back(n);
  std::map<std::string, std::vector<Score>> scores;
  for (int run = 0; run < flags.runs; ++run) {
    std::vector<double> fixed;
    const bool epoch = of.problem == "epoch";
    Scenario s = epoch ? OptimizerScenario(Rng::Derive(flags.seed, run), &fixed)
                       : HierarchyScenario(Rng::Derive(flags.seed, run), Comm::kDirect);
    if (!epoch) {  // the first vehicle of the 60 s bearings-only problem, planning alone
      s.vehicles.resize(1);
      s.vehicles.push_back(s.vehicles[0]);  // slot 1 is the one optimised; slot 0 sits far away
      s.vehicles[0].x_m = s.vehicles[0].y_m = 1e5;
      fixed.assign(s.steps, 0.0);
    }
    UtilityEvaluator ev;
    const std::string err = ev.Init(s);
    if (!err.empty()) throw std::runtime_error(err);
    ev.SetPlan(0, fixed.data());
    const double bound = s.vehicles[1].omega_max_rps;
    // The common starting candidates: the thesis's seeds (no previous plan) and random ones.
    auto starts = ThesisSeeds(s.steps, bound, nullptr, 0);
    Rng rng(Rng::Derive(flags.seed, run, 5));
    while (static_cast<int>(starts.size()) < pop) {
      std::vector<double> u(s.steps);
      for (double& x : u) x = rng.Uniform(-bound, bound);
      starts.push_back(u);
    }
    for (const std::string& name : names) {
      auto f = std::make_shared<Budgeted>();
      f->ev = &ev;
      f->steps = s.steps;
      f->bound = bound;
      f->budget = budget;
      const unsigned seed = static_cast<unsigned>(Rng::Derive(flags.seed, run, 100) & 0x7fffffff);
      const auto t0 = std::chrono::steady_clock::now();
      if (name == "meshsense-ga" || name == "meshsense-ga-thesis") {
        GaOptions ga;
        ga.max_evaluations = budget;
        ga.seed = seed;
        if (of.primitive_fraction >= 0) ga.primitive_fraction = of.primitive_fraction;
        if (of.polish_fraction >= 0) ga.polish_fraction = of.polish_fraction;
        if (name == "meshsense-ga-thesis") {  // the thesis's GA alone: population 10, no extras
          ga.population = 10;
          ga.guidance_seeds = false;
          ga.polish_fraction = 0;
        }
        if (name == "meshsense-ga") {
          // The planner's per-vehicle optimiser (OptimiseSlot): the thesis's seeds, pursuit
          // primitives, GA, gradient polish, all inside the budget.
          GaResult g = OptimiseSlot(s, &ev, 1, ga);
          if (g.evaluations > budget) throw std::logic_error("meshsense-ga overran its budget");
          f->evaluations = g.evaluations;
          f->best = g.value;
        } else {  // the thesis's GA alone on the common start candidates
          MaximiseGa([&](const double* u) { return (*f)(u); }, s.steps, bound, starts, ga);
        }
      } else {
        pagmo::problem prob{Udp{f}};
        pagmo::population p{prob, 0u, seed};
        for (const auto& x : starts) p.push_back(pagmo::vector_double(x.begin(), x.end()));
        pagmo::algorithm algo = MakePagmo(name, budget, pop, seed);
        algo.evolve(p);
      }
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      scores[name].push_back({f->best, f->evaluations, sec});
    }
    if ((run + 1) % 10 == 0 || run + 1 == flags.runs)
      Progress("optimizers",
               std::to_string(run + 1) + "/" + std::to_string(flags.runs) + " problems");
  }
  // Per problem, each algorithm's utility relative to the best any of them found.
  std::map<std::string, std::vector<double>> rel;
  std::map<std::string, int> wins;
  for (int run = 0; run < flags.runs; ++run) {
    double best = -std::numeric_limits<double>::infinity();
    for (const auto& n : names) best = std::max(best, scores[n][run].utility);
    for (const auto& n : names) {
      rel[n].push_back(best > 0 ? scores[n][run].utility / best : 1.0);
      wins[n] += scores[n][run].utility >= best - 1e-12 * std::abs(best);
    }
  }
  nlohmann::json results;
  for (const auto& n : names) {
    std::vector<double> u;
    double evals = 0, sec = 0;
    for (const auto& sc : scores[n]) {
      u.push_back(sc.utility);
      evals += sc.evaluations;
      sec += sc.seconds;
    }
    results[n] = {{"median_utility", Quantile(u, 0.5)},
                  {"mean_utility", std::accumulate(u.begin(), u.end(), 0.0) / u.size()},
                  {"evals_per_s", sec > 0 ? evals / sec : 0.0},
                  {"mean_evaluations", evals / u.size()},
                  {"median_fraction_of_best", Quantile(rel[n], 0.5)},
                  {"min_fraction_of_best", *std::min_element(rel[n].begin(), rel[n].end())},
                  {"best_on", wins[n]}};
  }
  nlohmann::json out;
  out["budget"] = budget;
  out["runs"] = flags.runs;
  out["population"] = pop;
  out["problem_class"] = of.problem;
  out["results"] = results;
  out["problem"] =
      "second vehicle of a two-aircraft multi-hop epoch, 10 turn rates, 3 RSSI emitters; score = "
      "best utility within the budget; start candidates straight, hard left, hard right and random "
      "for all; meshsense-ga is the planner's optimiser (OptimiseSlot), meshsense-ga-thesis the "
      "thesis's GA alone (population 10)";
  return out;
}

}  // namespace

void RegisterPlanningOptimizerCommands(CLI::App& app) {
  static OptFlags of;
  CLI::App* c = AddCommand(app, "optimizers",
                           "our GA against pagmo's algorithms on the planning utility at equal "
                           "evaluation budget",
                           50, [](const CommonFlags& f) { return RunOptimizers(f, of); });
  c->add_option("--budget", of.budget, "evaluations per problem (the thesis: 1000)")
      ->check(CLI::Range(20, 10000000));
  c->add_option("--primitive-fraction", of.primitive_fraction,
                "meshsense-ga: budget share of the pursuit-primitive search");
  c->add_option("--polish-fraction", of.polish_fraction,
                "meshsense-ga: budget share of the gradient polish");
  c->add_option("--problem", of.problem,
                "epoch (a 10 s planning epoch, default) or long (60 s bearings-only, one vehicle)")
      ->check(CLI::IsMember({"epoch", "long"}));
  c->add_option("--population", of.population,
                "population of the pagmo algorithms (10, the thesis's)");
}

}  // namespace meshsense::lab
