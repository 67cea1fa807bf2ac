// meshsense-lab mission-loop: the lab's closed loop (common/planning/closed_loop.h) on a mission
// scenario file (deploy/scenarios/*.yaml): the same emitters, aircraft, base, truth link model and
// search priors as `meshsense-mission run`, planned by the same rules as the live planner
// (multi-hop utility, formation roles beyond the horizon), with the fusion center's default filter
// (the Gaussian-sum UKF) on what the simulated mesh delivers. It is the reference the live
// mission's information at the base is compared with (docs/planner.md).

#include <cmath>
#include <stdexcept>

#include "common/lab/planning_experiments.h"
#include "common/planning/closed_loop.h"
#include "common/planning/rng.h"
#include "lab.h"
#include "services/planner/planner_core.h"
#include "services/sim/scenario.h"

namespace meshsense::lab {

namespace {

using namespace meshsense::planning;

struct MissionLoopFlags {
  std::string file;
  std::string order;  // empty: the scenario's mission.order, as the live mission flies it
  bool roles = true;
  int budget = 5000;
  double duration_s = 0;
};

ClosedLoopConfig MissionLoopConfig(const MissionLoopFlags& f, uint64_t seed,
                                   sim::Scenario* scenario) {
  const Config root = Config::Load(f.file);
  *scenario = sim::Scenario::FromConfig(root);
  const auto priors = planner::SearchPriorsFrom(root.Section("planner"));
  const sim::Scenario& sc = *scenario;
  // What the live mission does with the same file (docs/mission.md "The scenario's mission:
  // section"): its network and what the planners assume (`comm`), and the priority order.
  const Config mission = root.Section("mission");
  Comm comm = Comm::kMultihop;
  if (!ParseComm(mission.GetChoice("comm", "multihop", {"perfect", "direct", "multihop"}), &comm))
    throw std::invalid_argument(f.file + ": mission.comm");
  const std::string order =
      f.order.empty() ? mission.GetChoice("order", "given", {"given", "auto"}) : f.order;
  ClosedLoopConfig c;
  c.seed = Rng::Derive(seed, 81);
  c.duration_s = f.duration_s > 0 ? f.duration_s : sc.duration_s;
  c.network = comm;
  c.network_link = sc.link;
  c.listen_radius_m = sc.listen_radius_m;
  c.sigma_db = sc.sigma_db;
  c.gaussian_sum = true;  // the fusion center's live filter
  c.roles = f.roles;
  c.planner.ga.max_evaluations = f.budget;
  if (!ParseOrdering(order, &c.planner.ordering))
    throw std::invalid_argument("--order: given, reverse or auto");
  Scenario& s = c.planning;
  s.comm = comm;
  s.link = sc.link;
  s.base = sc.base;
  s.steps = 10;
  s.dt_s = 1.0;
  s.rssi_sigma_db = sc.sigma_db;
  s.listen_radius_m = sc.listen_radius_m;
  if (sc.emitters.empty()) throw std::invalid_argument(f.file + ": no emitters");
  c.beacon_rate_hz = sc.emitters.front().beacon_hz;
  s.measurements_per_step = c.beacon_rate_hz * s.dt_s;
  for (const auto& e : sc.emitters) {
    c.emitters.push_back(Vec4(e.x_m, e.y_m, e.kappa, e.alpha));
    // The base starts from the emitter's search prior, as the live planners do.
    Vec4 mean(e.x_m, e.y_m, e.kappa, e.alpha);
    double sigma = 300;
    for (const auto& p : priors)
      if (p.emitter_id == e.id) {
        mean = p.prior.mean;
        sigma = std::sqrt(p.prior.cov(0, 0));
      }
    c.initial_means.push_back(mean);
    c.initial_cov = Vec4(sigma * sigma, sigma * sigma, 1e-7, 2e-4).asDiagonal();
  }
  for (const auto& a : sc.aircraft) {
    VehicleState v;
    v.x_m = a.x_m;
    v.y_m = a.y_m;
    v.z_m = a.altitude_m;
    v.psi_rad = a.psi_rad;
    v.v0_mps = a.airframe.v0_mps;
    v.omega_max_rps = a.airframe.omega_max_rps;
    s.vehicles.push_back(v);
  }
  return c;
}

nlohmann::json RunMissionLoop(const CommonFlags& flags, const MissionLoopFlags& f) {
  nlohmann::json runs = nlohmann::json::array();
  std::vector<double> mi;
  std::string comm, order;  // what the runs flew (the same in every run)
  for (int r = 0; r < flags.runs; ++r) {
    const uint64_t seed = flags.seed + static_cast<uint64_t>(r);
    sim::Scenario sc;
    const ClosedLoopConfig c = MissionLoopConfig(f, seed, &sc);
    comm = CommName(c.network);
    order = OrderingName(c.planner.ordering);
    const ClosedLoopResult res = RunClosedLoop(c);
    if (res.t_s.empty()) throw std::runtime_error("the flight did not run (invalid scenario?)");
    nlohmann::json j;
    j["seed"] = seed;
    j["delivered_mi"] = res.delivered_mi;
    j["all_measurements_mi"] = res.all_mi;
    j["final_error_m"] = res.final_error_m;
    j["delivery_ratio"] = res.delivery_ratio();
    std::vector<double> per_vehicle;
    std::vector<int> max_hops;
    for (size_t n = 0; n < res.produced_by_vehicle.size(); ++n) {
      per_vehicle.push_back(res.produced_by_vehicle[n]
                                ? static_cast<double>(res.delivered_by_vehicle[n]) /
                                      static_cast<double>(res.produced_by_vehicle[n])
                                : 0.0);
      int m = 0;
      for (int h : res.hops[n]) m = std::max(m, h);
      max_hops.push_back(m);
    }
    j["delivery_ratio_by_vehicle"] = per_vehicle;
    j["max_route_hops_by_vehicle"] = max_hops;
    runs.push_back(j);
    mi.push_back(res.delivered_mi);
    Progress("mission-loop", sc.name + " seed " + std::to_string(seed) + ": MI " +
                                 std::to_string(res.delivered_mi));
  }
  std::sort(mi.begin(), mi.end());
  nlohmann::json out;
  out["scenario_file"] = f.file;
  out["runs"] = flags.runs;
  out["comm"] = comm;
  out["order"] = order;
  out["roles"] = f.roles;
  out["per_run"] = runs;
  out["delivered_mi_median"] = mi.empty() ? 0.0 : mi[mi.size() / 2];
  out["delivered_mi_min"] = mi.empty() ? 0.0 : mi.front();
  return out;
}

}  // namespace

void RegisterMissionLoopCommands(CLI::App& app) {
  static MissionLoopFlags mf;
  CLI::App* c = AddCommand(app, "mission-loop",
                           "the closed loop on a mission scenario file (the reference for "
                           "meshsense-mission's information at the base); run r uses seed S + r",
                           1, [](const CommonFlags& f) { return RunMissionLoop(f, mf); });
  c->add_option("scenario", mf.file, "scenario file (deploy/scenarios/*.yaml)")->required();
  c->add_option("--order", mf.order,
                "priority order: given, reverse or auto (default: the scenario's mission.order)");
  c->add_option("--budget", mf.budget, "GA evaluations per vehicle and epoch")
      ->check(CLI::Range(10, 10000000));
  c->add_option("--duration", mf.duration_s, "flight length [s] (0: the scenario's)");
  c->add_flag("--roles,!--no-roles", mf.roles,
              "plan without the formation stage (search pull only)");
}

}  // namespace meshsense::lab
