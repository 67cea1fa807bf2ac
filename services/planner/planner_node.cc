#include "planner_node.h"

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

namespace meshsense::planner {

PlannerConfig ConfigFrom(const Config& c, uint32_t node_id) {
  PlannerConfig p;
  p.vehicle_id = c.Get<uint32_t>("vehicle_id", node_id);
  const std::string order = c.GetChoice("order", "given", {"given", "auto"});
  p.auto_order = order == "auto";
  for (int64_t v : c.GetList<int64_t>("priority", {1, 2, 3, 4, 5, 6, 7, 8})) {
    if (v < 1 || v > 200) c.Fail("priority", "vehicle ids must be in [1, 200]");
    p.priority.push_back(static_cast<uint32_t>(v));
  }
  if (!p.auto_order &&
      std::find(p.priority.begin(), p.priority.end(), p.vehicle_id) == p.priority.end())
    c.Fail("priority", "does not list this vehicle (" + std::to_string(p.vehicle_id) + ")");
  p.epoch_s = c.GetInRange<double>("epoch_s", 5.0, 0.5, 600.0);
  p.step_s = c.GetInRange<double>("step_s", 1.0, 0.05, 60.0);
  p.steps = c.GetInRange<int>("steps", 10, 1, planning::kMaxSteps);
  p.lead_s = c.GetInRange<double>("lead_s", 4.0, 0.0, 600.0);
  p.slot_s = c.GetInRange<double>("slot_s", 0.8, 0.0, 60.0);
  if (p.lead_s >= p.epoch_s) c.Fail("lead_s", "must be shorter than epoch_s");
  if (p.steps * p.step_s < p.epoch_s)
    c.Fail("steps", "the horizon (steps x step_s) must cover one epoch");
  const std::string comm = c.GetChoice("comm", "multihop", {"perfect", "direct", "multihop"});
  planning::ParseComm(comm, &p.comm);
  p.link_prior = models::LinkModel::Erfc(c.GetInRange<double>("link.center_m", 461.0, 1.0, 1e5),
                                         c.GetInRange<double>("link.width_m", 195.0, 1.0, 1e5),
                                         c.GetInRange<double>("link.offset", 0.085, 0.0, 0.99));
  const auto base = c.GetList<double>("base", {0.0, 0.0, 2.0});
  if (base.size() != 3) c.Fail("base", "expected [x_m, y_m, z_m]");
  p.base = Eigen::Vector3d(base[0], base[1], base[2]);
  p.rssi_sigma_db = c.GetInRange<double>("rssi_sigma_db", 2.9, 0.01, 100.0);
  p.listen_radius_m = c.GetInRange<double>("listen_radius_m", 800.0, 0.0, 1e5);
  p.listen_margin_sigmas = c.GetInRange<double>("listen_margin_sigmas", 1.0, 0.0, 10.0);
  p.measurements_per_step = c.GetInRange<double>("measurements_per_step", 5.0, 0.01, 1000.0);
  try {
    p.airframe = models::Airframe::ByName(c.Get<std::string>("airframe", "tempest"));
  } catch (const std::invalid_argument& e) {
    c.Fail("airframe", e.what());
  }
  p.altitude_m = c.GetInRange<double>("altitude_m", 100.0, 1.0, 5000.0);
  p.ga.population = c.GetInRange<int>("ga.population", p.ga.population, 4, 1000);
  p.ga.max_evaluations = c.GetInRange<int>("ga.max_evaluations", 5000, 10, 10000000);
  p.ga.seed = c.Get<uint64_t>("ga.seed", 1);
  // Search: a pull towards targets that are still unknown (nats per km of the plan's end from
  // the nearest), strong enough to leave a target that is already localised, far below what a
  // useful measurement is worth.
  p.ga.approach_weight = c.GetInRange<double>("approach_nats_per_km", 0.05, 0.0, 10.0);
  p.ga.approach_min_sigma_m = c.GetInRange<double>("approach_min_sigma_m", 50.0, 0.0, 1e5);
  p.state_timeout_s = c.GetInRange<double>("state_timeout_s", 30.0, 0.1, 3600.0);
  // Beyond the horizon: the team's formation of sensors and relays (docs/planner.md, "Roles").
  p.roles = c.Get<bool>("roles.enabled", true);
  auto& r = p.role_options;
  r.standoff_m = c.GetInRange<double>("roles.standoff_m", r.standoff_m, 0.0, 1e4);
  r.sigma_ref_m = c.GetInRange<double>("roles.sigma_ref_m", r.sigma_ref_m, 0.1, 1e4);
  r.late_value = c.GetInRange<double>("roles.late_value", r.late_value, 0.0, 1.0);
  r.extra_sensor_gain =
      c.GetInRange<double>("roles.extra_sensor_gain", r.extra_sensor_gain, 0.0, 0.99);
  r.keep_margin = c.GetInRange<double>("roles.keep_margin", r.keep_margin, 0.0, 10.0);
  r.keep_slot_m = c.GetInRange<double>("roles.keep_slot_m", r.keep_slot_m, 0.0, 1e4);
  r.sensor_pull_nats_per_km =
      c.GetInRange<double>("roles.sensor_pull_nats_per_km", p.ga.approach_weight, 0.0, 100.0);
  r.relay_pull_nats_per_km =
      c.GetInRange<double>("roles.relay_pull_nats_per_km", r.relay_pull_nats_per_km, 0.0, 100.0);
  p.search = SearchPriorsFrom(c);
  return p;
}

PlannerNode::PlannerNode(Service& s)
    : s_(s),
      core_(ConfigFrom(s.section(), s.node_id())),
      states_(s.participant()),
      plans_in_(s.participant()),
      estimates_(s.participant(), dds::EndpointOptions::Profile("TargetEstimate_planner")),
      links_(s.participant(), dds::EndpointOptions::Profile("LinkModel_planner")),
      plans_out_(s.participant()) {
  const Config& c = s.section();
  // The optimiser's budget in clock seconds (wall = budget / sim speed): an epoch that runs out of
  // it still publishes the best plan found.
  budget_clock_s_ = c.GetInRange<double>("budget_s", 0.5, 0.001, 60.0);
  // 0: write each plan once (reliable, transient local); else also repeat it at this period.
  plan_repeat_s_ = c.GetInRange<double>("plan_repeat_s", 0.05, 0.0, 60.0);
  if (plan_repeat_s_ > 0 && plan_repeat_s_ < 0.01)
    c.Fail("plan_repeat_s", "is below 0.01 s (0 writes each plan once)");
  const bool use_link_model = c.Get<bool>("use_link_model", true);
  inputs_ = std::make_unique<PlannerInputs>(core_, s.health(), s.limits(), use_link_model);
  auto& h = s.health();
  for (const char* n :
       {"epochs", "deadline_epochs", "missing_plans", "planning_ms_last", "planning_ms_max",
        "utility_milli", "relay_epochs", "sensor_epochs", "role_relay_index", "follower_epochs",
        "true_plan_epochs", "plan_repeats", "missed_epochs", "over_budget_epochs", "estimates"})
    h.Counter(n);
  s.loop().OnData(states_, [this](const msg::VehicleState& v, const auto& info) {
    if (s_.Entitled(states_.WriterNode(info), v.vehicle_id(), "VehicleState"))
      inputs_->OnVehicleState(v, s_.ValidationNowNs());
  });
  s.loop().OnData(plans_in_, [this](const msg::Plan& m, const auto& info) {
    if (s_.Entitled(plans_in_.WriterNode(info), m.vehicle_id(), "Plan"))
      inputs_->OnPlan(m, s_.ValidationNowNs());
  });
  s.loop().OnData(estimates_, [this](const msg::TargetEstimate& e, const auto&) {
    inputs_->OnEstimate(e, s_.ValidationNowNs());
    newest_estimate_ns_.store(core_.newest_estimate_ns());
  });
  s.loop().OnData(links_, [this](const msg::LinkModel& m, const auto&) {
    inputs_->OnLinkModel(m, s_.ValidationNowNs());
  });
  // Plan writers matched (every planner of the team, this one included, once discovery is done):
  // the launcher starts the flight when every planner has them all (docs/mission.md "Phases").
  s.OnHealth([this](Health& hh) {
    hh.Set("plan_writers", plans_in_.Matched());
    // How old the newest estimate held is (clock ms; 0 before the first): estimates cross the
    // mesh from the ground station, and a planner that stops hearing them plans on stale ones.
    const int64_t newest = newest_estimate_ns_.load(), now = s_.ValidationNowNs();
    hh.Set("estimate_age_ms", newest > 0 && now > newest ? (now - newest) / 1000000 : 0);
  });
  s.loop().Every(s.clock(), 0.1, [this] { Tick(); });
  if (plan_repeat_s_ > 0) s.loop().Every(s.clock(), plan_repeat_s_, [this] { Repeat(); });
}

void PlannerNode::Repeat() {
  if (!last_plan_ || plan_repeat_s_ <= 0 || !s_.clock().Valid()) return;
  const int64_t now = s_.clock().NowNs();
  if (now >= last_plan_end_ns_) {
    last_plan_.reset();
    return;
  }
  if (static_cast<double>(now - last_write_ns_) < plan_repeat_s_ * 1e9 - 1e6) return;
  last_plan_->stamp_ns(now);
  plans_out_.Write(*last_plan_);
  last_write_ns_ = now;
  s_.health().Counter("plan_repeats").fetch_add(1);
}

void PlannerNode::Tick() {
  if (!s_.clock().Valid()) return;
  // The wall-clock budget follows the clock's speed.
  const double wall_budget_s = budget_clock_s_ / std::max(1e-3, s_.clock().Speed());
  const auto d = core_.Tick(s_.clock().NowNs(), wall_budget_s);
  auto& h = s_.health();
  if (d.why == "missed") {
    h.Counter("missed_epochs").fetch_add(1);
    spdlog::warn("epoch {} missed: the planner got to it after the epoch had begun", d.epoch);
  }
  if (!d.plan) return;
  if (d.result.planning_time_s > 1.5 * wall_budget_s + 0.005) {
    h.Counter("over_budget_epochs").fetch_add(1);
    spdlog::warn("epoch {}: planning took {:.1f} ms of a {:.1f} ms wall-clock budget", d.epoch,
                 d.result.planning_time_s * 1e3, wall_budget_s * 1e3);
  }
  h.Counter("epochs").fetch_add(1);
  if (d.why.rfind("deadline", 0) == 0) h.Counter("deadline_epochs").fetch_add(1);
  if (d.why.find("transit") != std::string::npos) h.Counter("transit_epochs").fetch_add(1);
  h.Counter("missing_plans").fetch_add(static_cast<uint64_t>(d.missing));
  if (d.team > 0) {
    const bool relay = d.role.role == planning::Role::kRelay;
    const std::string role = (relay ? "relay " + std::to_string(d.role.relay_index) : "sensor") +
                             " of target " + std::to_string(d.role.target);
    if (role != last_role_)
      spdlog::info("epoch {}: role {} at ({:.0f}, {:.0f}) in a team of {} ({})", d.epoch, role,
                   d.role.goal.x(), d.role.goal.y(), d.team,
                   d.adopted ? "the formation of an aircraft before" : "own formation");
    last_role_ = role;
    h.Counter(relay ? "relay_epochs" : "sensor_epochs").fetch_add(1);
    h.Set("role_relay_index", relay ? static_cast<uint64_t>(d.role.relay_index) : 0);
  }
  const uint64_t ms = static_cast<uint64_t>(std::llround(d.result.planning_time_s * 1000.0));
  h.Set("planning_ms_last", ms);
  if (ms > h.Value("planning_ms_max")) h.Set("planning_ms_max", ms);
  h.Set("utility_milli", static_cast<uint64_t>(std::max(0.0, d.result.utility * 1000.0)));
  if (d.result.priority > 1) {
    // The epoch-protocol measure: planned with the true plans of every aircraft before it.
    h.Counter("follower_epochs").fetch_add(1);
    if (d.missing == 0) h.Counter("true_plan_epochs").fetch_add(1);
  }
  last_plan_ = ToMsg(d.result, s_.node_id(), s_.clock().NowNs());
  last_plan_end_ns_ = d.result.start_ns +
                      static_cast<int64_t>(std::llround(
                          d.result.dt_s * 1e9 * static_cast<double>(d.result.turn_rates.size())));
  last_write_ns_ = s_.clock().NowNs();
  plans_out_.Write(*last_plan_);
  spdlog::debug("epoch {}: priority {}, J {:.3f}, {} evaluations in {:.1f} ms ({}, {} missing)",
                d.epoch, d.result.priority, d.result.utility, d.result.evaluations,
                d.result.planning_time_s * 1e3, d.why, d.missing);
}

}  // namespace meshsense::planner
