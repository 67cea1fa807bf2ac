// Chapter 3.3.2 experiments (issue 4): `hierarchy` (hierarchical vs centralised planning,
// bearings-only, Fig. 3.7) and `ordering` (the relay chain of Fig. 3.8-3.11).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/lab/planning_experiments.h"
#include "common/planning/planner.h"
#include "common/planning/rng.h"
#include "common/planning/utility.h"
#include "lab.h"

namespace meshsense::lab {

namespace {

using namespace planning;

struct RatioFlags {
  std::string comm = "direct";
  std::string order = "auto";  // hierarchy reports auto by default; ordering needs --order
  int budget = 5000;           // GA evaluations per vehicle and pass
  int block = 0;               // steps per gene (0: the command's default)
  int steps = 0;               // horizon (0: the command's default)
  int threads = 2;             // results do not depend on it
  int reference_rounds = 3;
  int reference_joint = 10000;
  double sensor_sigma_m = 5.0;  // hierarchy: bearing sensor position error
  int orders_tried = 0;         // auto: every vehicle leads once
};

CentralOptions ReferenceOptions(const GaOptions& ga, const RatioFlags& f, uint64_t seed) {
  CentralOptions co;
  co.ga = ga;
  co.ga.seed = seed;
  co.max_rounds = f.reference_rounds;
  co.refine_starts = 2;
  co.joint_evaluations = f.reference_joint;
  co.polish_rounds = 2;
  return co;
}

nlohmann::json RatioJson(const RatioStats& st) {
  nlohmann::json out;
  out["runs"] = st.runs;
  out["ratio_min"] = st.min;
  out["ratio_p10"] = st.p10;
  out["ratio_median"] = st.median;
  out["ratio_mean"] = st.mean;
  out["frac_ge_0_85"] = st.frac_ge_0_85;
  out["frac_ge_0_95"] = st.frac_ge_0_95;
  out["frac_lt_0_5"] = st.frac_lt_0_5;
  return out;
}

// Every planner of the comparison on one problem, and the centralised reference seeded with all
// of them (so the reference, hence each ratio, does not depend on which one --order reports).
const std::vector<std::string>& PlannerNames() {
  static const std::vector<std::string> names = {"given", "reverse", "auto"};
  return names;
}

struct RunOut {
  std::vector<double> utility;      // by PlannerNames()
  std::vector<double> far_hops;     // mean hops of the vehicle farthest down the priority list
  std::vector<double> evaluations;  // utility evaluations each planner spent
  double reference = 0;
};

RunOut ComparePlanners(const Scenario& s, const GaOptions& ga, const RatioFlags& f,
                       uint64_t reference_seed) {
  std::vector<PlanResult> plans;
  plans.push_back(PlanHierarchical(s, OrderFor(s, Ordering::kGiven), ga));
  plans.push_back(PlanHierarchical(s, OrderFor(s, Ordering::kReverse), ga));
  PlannerOptions ao;
  ao.ga = ga;
  ao.ordering = Ordering::kAuto;
  ao.orders_tried = f.orders_tried;
  plans.push_back(PlanEpoch(s, ao));
  std::vector<Plan> starts;
  for (const auto& p : plans) starts.push_back(p.plan);
  const PlanResult c = PlanCentralised(s, starts, ReferenceOptions(ga, f, reference_seed));
  RunOut o;
  o.reference = c.utility;
  for (const auto& p : plans) {
    o.utility.push_back(p.utility);
    o.evaluations.push_back(p.evaluations);
    UtilityDetails d;
    EvaluatePlan(s, p.plan, &d);
    double hops = 0;
    for (int h : d.hops.back()) hops += std::max(h, 0);
    o.far_hops.push_back(hops / s.steps);
  }
  return o;
}

const char* kReferenceDoc =
    "best of: the plans of every planner compared (hierarchical in the given and reverse orders, "
    "auto); best-response (block-coordinate) ascent to a fixed point from the best "
    "two; a joint GA over all vehicles seeded with those; a final best-response polish";

int PlannerIndex(const std::string& order) {
  const auto& names = PlannerNames();
  const auto it = std::find(names.begin(), names.end(), order);
  if (it == names.end()) throw std::invalid_argument("--order: given, reverse or auto");
  return static_cast<int>(it - names.begin());
}

nlohmann::json Summarise(const std::vector<RunOut>& runs, int chosen) {
  std::vector<double> jc;
  for (const auto& r : runs) jc.push_back(r.reference);
  nlohmann::json planners, out;
  for (size_t i = 0; i < PlannerNames().size(); ++i) {
    std::vector<double> ratios, ju, hops, evals;
    for (const auto& r : runs) {
      evals.push_back(r.evaluations[i]);
      ratios.push_back(r.reference > 0 ? r.utility[i] / r.reference : 1.0);
      ju.push_back(r.utility[i]);
      hops.push_back(r.far_hops[i]);
    }
    nlohmann::json j = RatioJson(SummariseRatios(ratios));
    j["median_utility"] = Quantile(ju, 0.5);
    j["median_hops_last_planner"] = Quantile(hops, 0.5);
    j["median_evaluations"] = Quantile(evals, 0.5);
    if (static_cast<int>(i) == chosen) {
      out = j;
      out["ratios"] = ratios;
    }
    planners[PlannerNames()[i]] = j;
  }
  out["order"] = PlannerNames()[chosen];
  out["planners"] = planners;
  out["median_utility_centralised"] = Quantile(jc, 0.5);
  out["reference"] = kReferenceDoc;
  return out;
}

// Every planner over flags.runs scenarios, make(seed, steps) each; the keys both experiments share.
template <class Make>
nlohmann::json CompareOverRuns(const CommonFlags& flags, const RatioFlags& f, const char* name,
                               int default_steps, const Make& make) {
  const int chosen = PlannerIndex(f.order);
  const int steps = f.steps > 0 ? f.steps : default_steps;
  const int block = f.block > 0 ? f.block : 1;
  const auto t0 = std::chrono::steady_clock::now();
  auto runs = ParallelJobs<RunOut>(flags.runs, f.threads, name, "runs", 10, [&](int run) {
    const Scenario s = make(Rng::Derive(flags.seed, run), steps);
    GaOptions ga;
    ga.max_evaluations = f.budget;
    ga.block = block;
    ga.seed = Rng::Derive(flags.seed, run, 1);
    return ComparePlanners(s, ga, f, Rng::Derive(flags.seed, run, 2));
  });
  nlohmann::json out = Summarise(runs, chosen);
  out["steps"] = steps;
  out["budget_per_vehicle"] = f.budget;
  out["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

nlohmann::json RunHierarchy(const CommonFlags& flags, const RatioFlags& f) {
  Comm comm;
  if (!ParseComm(f.comm, &comm)) throw std::invalid_argument("--comm: perfect, direct or multihop");
  nlohmann::json out = CompareOverRuns(flags, f, "hierarchy", 60, [&](auto seed, int steps) {
    Scenario s = HierarchyScenario(seed, comm, steps);
    s.bearing_sensor_sigma_m = f.sensor_sigma_m;
    return s;
  });
  out["comm"] = CommName(comm);
  out["block_steps"] = f.block > 0 ? f.block : 1;
  out["bearing_sensor_sigma_m"] = f.sensor_sigma_m;
  return out;
}

nlohmann::json RunOrdering(const CommonFlags& flags, const RatioFlags& f) {
  nlohmann::json out = CompareOverRuns(flags, f, "ordering", 10, [](auto seed, int steps) {
    return RelayChainScenario(seed, steps);
  });
  out["comm"] = "multihop";
  return out;
}

void CommonRatioFlags(CLI::App* c, RatioFlags* f) {
  c->add_option("--budget", f->budget, "GA evaluations per vehicle and pass")
      ->check(CLI::Range(10, 10000000));
  c->add_option("--block", f->block, "steps per GA gene (turn rate held)");
  c->add_option("--steps", f->steps, "horizon steps of 1 s")->check(CLI::Range(1, kMaxSteps));
  c->add_option("--threads", f->threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 64));
  c->add_option("--orders-tried", f->orders_tried,
                "auto: orders tried, nearest-first and its rotations (0: all)");
  c->add_option("--reference-rounds", f->reference_rounds,
                "best-response rounds of the centralised reference");
  c->add_option("--reference-joint", f->reference_joint,
                "joint GA evaluations of the centralised reference");
}

}  // namespace

void RegisterPlanningHierarchyCommands(CLI::App& app) {
  static RatioFlags hf;
  CLI::App* h = AddCommand(app, "hierarchy",
                           "ch. 3.3.2: hierarchical / centralised utility, 3 aircraft, 3 "
                           "bearings-only targets, 60 s",
                           100, [](const CommonFlags& f) { return RunHierarchy(f, hf); });
  h->add_option("--comm", hf.comm, "perfect, direct or multihop");
  h->add_option("--order", hf.order, "planner reported: given, reverse or auto");
  h->add_option("--sensor-sigma", hf.sensor_sigma_m,
                "sensor position error in the bearing variance [m] (0: pure angular model)");
  CommonRatioFlags(h, &hf);

  static RatioFlags of;
  CLI::App* o = AddCommand(app, "ordering",
                           "Fig. 3.8-3.11: relay chain of 4 aircraft to a far emitter, "
                           "hierarchical / centralised by priority order",
                           100, [](const CommonFlags& f) { return RunOrdering(f, of); });
  o->add_option("--order", of.order, "given, reverse or auto");
  CommonRatioFlags(o, &of);
}

}  // namespace meshsense::lab
