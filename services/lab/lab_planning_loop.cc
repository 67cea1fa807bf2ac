// Chapter 6 closed-loop experiments (issue 4): `planning-gain` (6.1.1, one aircraft planned vs an
// irregular waypoint pattern) and `comm-aware` (6.3, planning with and without the link model).
// Both fly the receding-horizon loop of common/planning/closed_loop.h with the estimation core's
// UKF at the base and packet loss drawn from the link model.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/lab/loop_experiments.h"
#include "common/lab/planning_experiments.h"
#include "common/planning/rng.h"
#include "lab.h"

namespace meshsense::lab {

namespace {

using namespace planning;

struct LoopFlags {
  std::string scenario = "two-uav-far";
  int budget = 5000;
  std::string order = "auto";
  double duration_s = 0;  // 0: the experiment's default
  int threads = 2;        // results do not depend on it
  double shadow_db = -1;  // < 0: the experiment's default
  double shadow_distance_m = -1;
  bool trace = false;          // planning-gain: per-run error and range series in the JSON
  std::string filter = "ukf";  // the base's filter: ukf (the thesis's) or gs-ukf
  bool roles = false;          // comm-aware: plan beyond the horizon with the team's formation
};

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

void Configure(ClosedLoopConfig* c, const LoopFlags& f) {
  c->planner.ga.max_evaluations = f.budget;
  Ordering o;
  if (!ParseOrdering(f.order, &o)) throw std::invalid_argument("--order: given, reverse or auto");
  c->planner.ordering = o;
  if (f.duration_s > 0) c->duration_s = f.duration_s;
  if (f.shadow_db >= 0) c->shadow_sigma_db = f.shadow_db;
  if (f.shadow_distance_m > 0) c->shadow_distance_m = f.shadow_distance_m;
  c->gaussian_sum = f.filter == "gs-ukf";
}

nlohmann::json RunPlanningGain(const CommonFlags& flags, const LoopFlags& f) {
  // Job 2r: run r planned; 2r+1: the same run (truth, start, noise seed) unplanned.
  auto res = ParallelJobs<ClosedLoopResult>(
      2 * flags.runs, f.threads, "planning-gain", "flights", 1, [&](int i) {
        ClosedLoopConfig c = PlanningGainConfig(Rng::Derive(flags.seed, i / 2), i % 2 == 0);
        Configure(&c, f);
        return RunClosedLoop(c);
      });
  const double horizon = std::min(180.0, f.duration_s > 0 ? f.duration_s : 180.0);
  std::vector<double> rms_p, rms_u, fin_p, fin_u, mi_p, mi_u;
  for (int r = 0; r < flags.runs; ++r) {
    const auto& p = res[2 * r];
    const auto& u = res[2 * r + 1];
    if (p.t_s.empty() || u.t_s.empty()) throw std::runtime_error("a flight did not run");
    rms_p.push_back(p.RmsUntil(horizon));
    rms_u.push_back(u.RmsUntil(horizon));
    fin_p.push_back(p.ErrorAt(horizon));
    fin_u.push_back(u.ErrorAt(horizon));
    mi_p.push_back(p.delivered_mi);
    mi_u.push_back(u.delivered_mi);
  }
  nlohmann::json out;
  out["runs"] = flags.runs;
  out["rms_planned_m"] = Mean(rms_p);
  out["rms_unplanned_m"] = Mean(rms_u);
  out["final_planned_m"] = Mean(fin_p);
  out["final_unplanned_m"] = Mean(fin_u);
  out["rms_ratio"] = Mean(rms_p) / Mean(rms_u);
  out["median_rms_planned_m"] = Quantile(rms_p, 0.5);
  out["median_rms_unplanned_m"] = Quantile(rms_u, 0.5);
  if (f.trace) {
    // Per run and side: the fused error and the aircraft's horizontal range to the emitter,
    // sampled every 5 s over the window.
    nlohmann::json tr = nlohmann::json::array();
    for (int r = 0; r < flags.runs; ++r) {
      nlohmann::json run;
      for (int side = 0; side < 2; ++side) {
        const auto& x = res[2 * r + side];
        const auto e = PlanningGainConfig(Rng::Derive(flags.seed, r), side == 0).emitters[0];
        std::vector<double> err, range;
        for (size_t i = 0; i < x.t_s.size() && x.t_s[i] <= horizon + 1e-9; i += 5) {
          err.push_back(x.error_m[0][i]);
          range.push_back(std::hypot(x.path[0][i][0] - e[0], x.path[0][i][1] - e[1]));
        }
        run[side == 0 ? "planned" : "unplanned"] = {{"error_m", err}, {"range_m", range}};
      }
      tr.push_back(run);
    }
    out["trace"] = tr;
  }
  out["rms_planned_runs_m"] = rms_p;
  out["rms_unplanned_runs_m"] = rms_u;
  out["mi_planned"] = Mean(mi_p);
  out["mi_unplanned"] = Mean(mi_u);
  out["window_s"] = horizon;
  out["shadow_db"] = f.shadow_db >= 0 ? f.shadow_db : 4.0;
  out["budget_per_epoch"] = f.budget;
  out["filter"] = f.filter;
  return out;
}

nlohmann::json SideJson(const std::vector<ClosedLoopResult>& res, bool chain) {
  std::vector<double> fin, rms, mi, all_mi, ratio, hops_far, hops_max;
  for (const auto& r : res) {
    fin.push_back(Mean(r.final_error_m));
    rms.push_back(Mean(r.rms_error_m));
    mi.push_back(r.delivered_mi);
    all_mi.push_back(r.all_mi);
    ratio.push_back(r.delivery_ratio());
    // Route length of the vehicle with the longest route, median over the second half.
    std::vector<double> hm;
    for (size_t i = r.t_s.size() / 2; i < r.t_s.size(); ++i) {
      int m = 0;
      for (const auto& h : r.hops) m = std::max(m, h[i]);
      hm.push_back(m);
    }
    hops_max.push_back(Quantile(hm, 0.5));
  }
  nlohmann::json j;
  j["final_error_m"] = Mean(fin);
  j["rms_error_m"] = Mean(rms);
  j["delivered_mi"] = Mean(mi);
  j["all_measurements_mi"] = Mean(all_mi);
  j["mi_fraction_delivered"] = Mean(all_mi) > 0 ? Mean(mi) / Mean(all_mi) : 0.0;
  j["delivery_ratio"] = Mean(ratio);
  j["median_final_error_m"] = Quantile(fin, 0.5);
  j["max_route_hops"] = Quantile(hops_max, 0.5);
  if (chain) {
    std::vector<double> per_vehicle;
    for (size_t n = 0; n < res.front().produced_by_vehicle.size(); ++n) {
      std::vector<double> d;
      for (const auto& r : res)
        if (r.produced_by_vehicle[n] > 0)
          d.push_back(static_cast<double>(r.delivered_by_vehicle[n]) / r.produced_by_vehicle[n]);
      per_vehicle.push_back(Mean(d));
    }
    j["delivery_ratio_by_vehicle"] = per_vehicle;
  }
  return j;
}

nlohmann::json RunCommAware(const CommonFlags& flags, const LoopFlags& f) {
  const auto& names = CommAwareScenarios();
  if (std::find(names.begin(), names.end(), f.scenario) == names.end())
    throw std::invalid_argument(
        "--scenario: two-uav-far, two-uav-three-targets, "
        "three-uav-two-targets or four-uav-chain");
  // Job 2r: run r comm-aware; 2r+1: the same run planned for sensing only.
  auto res = ParallelJobs<ClosedLoopResult>(
      2 * flags.runs, f.threads, "comm-aware", "flights", 1, [&](int i) {
        ClosedLoopConfig c =
            CommAwareConfig(f.scenario, Rng::Derive(flags.seed, i / 2), i % 2 == 0);
        Configure(&c, f);
        c.roles = f.roles && i % 2 == 0;  // the formation is a comm-aware rule
        return RunClosedLoop(c);
      });
  std::vector<ClosedLoopResult> aware, sensing;
  for (int r = 0; r < flags.runs; ++r) {
    if (res[2 * r].t_s.empty() || res[2 * r + 1].t_s.empty())
      throw std::runtime_error("a flight did not run");
    aware.push_back(res[2 * r]);
    sensing.push_back(res[2 * r + 1]);
  }
  const bool chain = f.scenario == "four-uav-chain";
  nlohmann::json out;
  out["scenario"] = f.scenario;
  out["runs"] = flags.runs;
  out["comm_aware"] = SideJson(aware, chain);
  out["sensing_only"] = SideJson(sensing, chain);
  out["duration_s"] = aware.front().t_s.back();
  out["order"] = f.order;
  out["budget_per_vehicle"] = f.budget;
  out["filter"] = f.filter;
  out["roles"] = f.roles;
  if (chain) out["relay_chain_hops"] = out["comm_aware"]["max_route_hops"];
  return out;
}

void LoopOptions(CLI::App* c, LoopFlags* f) {
  c->add_option("--budget", f->budget, "GA evaluations per vehicle and epoch")
      ->check(CLI::Range(10, 10000000));
  c->add_option("--order", f->order, "priority order: given, reverse or auto");
  c->add_option("--duration", f->duration_s, "flight length [s] (0: the experiment's)");
  c->add_option("--threads", f->threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 64));
  c->add_option(
      "--shadow-db", f->shadow_db,
      "correlated log-normal shadowing std [dB] (0: docs/models.md's white Gaussian channel)");
  c->add_option("--shadow-distance", f->shadow_distance_m, "shadowing decorrelation distance [m]");
  c->add_option("--filter", f->filter, "the base's filter: ukf (the thesis's) or gs-ukf")
      ->check(CLI::IsMember({"ukf", "gs-ukf"}));
}

}  // namespace

void RegisterPlanningLoopCommands(CLI::App& app) {
  static LoopFlags gf;
  CLI::App* g = AddCommand(app, "planning-gain",
                           "ch. 6.1.1: one aircraft near the base, planned vs an irregular "
                           "waypoint pattern, RMS error over the first 3 minutes",
                           20, [](const CommonFlags& f) { return RunPlanningGain(f, gf); });
  LoopOptions(g, &gf);
  g->add_flag("--trace", gf.trace, "add per-run error and range series (every 5 s) to the JSON");

  static LoopFlags cf;
  CLI::App* c = AddCommand(app, "comm-aware",
                           "ch. 6.3: multi-aircraft localisation planned with and without the "
                           "link model (multi-hop network)",
                           5, [](const CommonFlags& f) { return RunCommAware(f, cf); });
  c->add_option("--scenario", cf.scenario,
                "two-uav-far, two-uav-three-targets, three-uav-two-targets, four-uav-chain");
  c->add_flag("--roles", cf.roles,
              "comm-aware side plans beyond the horizon with the team's formation of sensors and "
              "relays (the live planner's rule, docs/planner.md)");
  LoopOptions(c, &cf);
}

}  // namespace meshsense::lab
