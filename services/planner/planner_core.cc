// The epoch protocol (docs/planner.md "Epoch protocol"): inputs held, the priority order, and
// each epoch's plan. What an epoch plans with is planner_scenario.cc.
#include "planner_core.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "common/models/bearing.h"
#include "common/planning/planner.h"
#include "common/planning/utility.h"
#include "common/util/units.h"

namespace meshsense::planner {

namespace {

constexpr double kNs = 1e9;

models::Pose2 Fly(models::Pose2 p, const std::vector<double>& rates, int64_t from_rel_ns,
                  int64_t to_rel_ns, double dt_s, double v) {
  // Integrates exactly over [from, to] (relative to the plan's start) through the
  // piecewise-constant schedule; before 0 and after the last step the aircraft flies straight.
  const int64_t dt_ns = SecondsToNs(dt_s);
  int64_t t = from_rel_ns;
  while (t < to_rel_ns) {
    int64_t step_end;
    double u = 0;
    if (t < 0) {
      step_end = std::min<int64_t>(0, to_rel_ns);
    } else {
      const int64_t i = t / dt_ns;
      if (i < static_cast<int64_t>(rates.size())) {
        u = rates[static_cast<size_t>(i)];
        step_end = std::min<int64_t>((i + 1) * dt_ns, to_rel_ns);
      } else {
        step_end = to_rel_ns;
      }
    }
    p = models::UnicycleStep(p, u, v, static_cast<double>(step_end - t) / kNs);
    t = step_end;
  }
  return p;
}

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t x = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  x ^= x >> 31;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  return x;
}

}  // namespace

models::Pose2 PoseAt(const PlanRecord& plan, int64_t t_ns) {
  return Fly(plan.start, plan.turn_rates, 0, t_ns - plan.start_ns, plan.dt_s, plan.speed_mps);
}

models::Pose2 PoseAt(const PlanRecord& plan, const models::Pose2& from, int64_t from_ns,
                     int64_t t_ns, double speed_mps) {
  return Fly(from, plan.turn_rates, from_ns - plan.start_ns, t_ns - plan.start_ns, plan.dt_s,
             speed_mps);
}

std::vector<double> ShiftedRates(const PlanRecord& plan, int64_t t_ns, int steps, double dt_s) {
  std::vector<double> out(static_cast<size_t>(steps), 0.0);
  for (int i = 0; i < steps; ++i) {
    // The plan's rate at the middle of our step i.
    const double mid = static_cast<double>(t_ns - plan.start_ns) / kNs + (i + 0.5) * dt_s;
    const long j = static_cast<long>(std::floor(mid / plan.dt_s));
    if (j >= 0 && j < static_cast<long>(plan.turn_rates.size()))
      out[i] = plan.turn_rates[static_cast<size_t>(j)];
  }
  return out;
}

PlannerCore::PlannerCore(PlannerConfig config) : c_(std::move(config)), link_(c_.link_prior) {}

void PlannerCore::OnVehicleState(uint32_t id, const Observed& s) {
  auto it = states_.find(id);
  if (it == states_.end() || s.stamp_ns >= it->second.stamp_ns) states_[id] = s;
}

void PlannerCore::OnPlan(const PlanRecord& p) {
  auto it = plans_.find(p.vehicle_id);
  if (it == plans_.end() || p.epoch >= it->second.epoch) plans_[p.vehicle_id] = p;
}

void PlannerCore::OnEstimate(uint32_t emitter, const EstimateRecord& e) {
  if (!estimates_.count(emitter) && estimates_.size() >= kMaxEmitters) {
    // Bounded (docs/operations.md): a new emitter beyond the limit replaces the one whose newest
    // estimate is the oldest. Vehicle ids are bounded by validation (the mission's list).
    const auto newest = [](const std::map<bool, EstimateRecord>& by) {
      int64_t t = 0;
      for (const auto& [kind, r] : by) t = std::max(t, r.stamp_ns);
      return t;
    };
    auto oldest = estimates_.begin();
    for (auto it = estimates_.begin(); it != estimates_.end(); ++it)
      if (newest(it->second) < newest(oldest->second)) oldest = it;
    if (newest(oldest->second) >= e.stamp_ns) return;  // older than everything held
    estimates_.erase(oldest);
  }
  auto& slot = estimates_[emitter][e.batch];
  if (e.stamp_ns < slot.stamp_ns) return;
  slot = e;
  // Validation lets through any symmetric PSD covariance; a singular or astronomically large one
  // makes the information utility infinite (found by fuzzing). Plan with its eigenvalues held in
  // [1e-6, 1e12] (a micrometre to a thousand kilometres): the same plans for every estimate a
  // real filter makes.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(0.5 * (e.cov + e.cov.transpose()));
  if (eig.info() == Eigen::Success) {
    const Eigen::Vector4d l = eig.eigenvalues().cwiseMax(1e-6).cwiseMin(1e12);
    slot.cov = eig.eigenvectors() * l.asDiagonal() * eig.eigenvectors().transpose();
  }
}

int64_t PlannerCore::newest_estimate_ns() const {
  int64_t t = 0;
  for (const auto& [id, by_kind] : estimates_)
    for (const auto& [batch, e] : by_kind) t = std::max(t, e.stamp_ns);
  return t;
}

int64_t PlannerCore::EpochStartNs(uint32_t k) const {
  return static_cast<int64_t>(k) * SecondsToNs(c_.epoch_s);
}

uint32_t PlannerCore::EpochFor(int64_t now_ns) const {
  if (now_ns <= 0) return 0;
  return static_cast<uint32_t>((now_ns + SecondsToNs(c_.lead_s)) / SecondsToNs(c_.epoch_s));
}

std::optional<PlanRecord> PlannerCore::LatestPlan(uint32_t v) const {
  auto it = plans_.find(v);
  if (it == plans_.end()) return std::nullopt;
  return it->second;
}

std::vector<uint32_t> PlannerCore::Order(uint32_t k) const {
  std::vector<uint32_t> known;
  for (const auto& [id, s] : states_) known.push_back(id);
  for (const auto& [id, p] : plans_)
    if (std::find(known.begin(), known.end(), id) == known.end()) known.push_back(id);
  if (std::find(known.begin(), known.end(), c_.vehicle_id) == known.end())
    known.push_back(c_.vehicle_id);
  if (!c_.auto_order) {
    std::vector<uint32_t> order;
    for (uint32_t v : c_.priority)
      if (std::find(known.begin(), known.end(), v) != known.end() || v == c_.vehicle_id)
        order.push_back(v);
    return order;
  }
  // Auto: nearest to the base first, from what every aircraft holds alike (CommonPosition).
  std::vector<std::pair<double, uint32_t>> d;
  for (uint32_t v : known) {
    double x = 0, y = 0;
    if (!CommonPosition(v, k, &x, &y)) continue;
    // Quantise to 1 m so that tiny differences in what two aircraft hold cannot reorder them.
    d.emplace_back(std::round(std::hypot(x - c_.base.x(), y - c_.base.y())), v);
  }
  std::sort(d.begin(), d.end());
  std::vector<uint32_t> order;
  for (const auto& [dist, v] : d) order.push_back(v);
  return order;
}

int PlannerCore::Position(const std::vector<uint32_t>& order) const {
  auto it = std::find(order.begin(), order.end(), c_.vehicle_id);
  return it == order.end() ? -1 : static_cast<int>(it - order.begin());
}

PlannerCore::Decision PlannerCore::Tick(int64_t now_ns, double wall_budget_s) {
  Decision d;
  const uint32_t k = EpochFor(now_ns);
  d.epoch = k;
  if (k == 0 || k <= last_planned_) return d;
  const int64_t tk = EpochStartNs(k);
  if (now_ns > tk + SecondsToNs(c_.step_s)) {
    last_planned_ = k;  // too late for this epoch; the next one opens in time
    d.why = "missed";
    return d;
  }
  const auto order = Order(k);
  const int p = Position(order);
  if (p < 0) return d;
  bool all_held = true;
  for (int i = 0; i < p; ++i) {
    auto it = plans_.find(order[i]);
    if (it == plans_.end() || it->second.epoch != k) all_held = false;
  }
  const int64_t deadline = tk - SecondsToNs(c_.lead_s) + SecondsToNs(c_.slot_s * (p + 1));
  if (!all_held && now_ns < deadline) return d;
  d.why = all_held ? "all higher-priority plans held" : "deadline";

  planning::Scenario s;
  planning::Plan start;
  int missing = 0;
  std::string error;
  std::vector<uint32_t> ids;
  int me = 0;
  std::vector<uint32_t> target_ids;
  if (!BuildScenario(k, &s, &start, &missing, &error, &ids, &me, &target_ids)) {
    d.why = error;
    return d;
  }
  if (c_.roles && !s.targets.empty()) {
    // Beyond the horizon: every vehicle of the scenario is pulled towards its formation slot,
    // the formation of the highest-priority aircraft whose plan carries one (so that the whole
    // team flies one formation), else this aircraft's own.
    planning::Formation f;
    std::map<uint32_t, planning::RoleSlot> roles;
    if (!AdoptFormation(k, order, p, &roles, &f) || !roles.count(c_.vehicle_id)) {
      roles = Roles(k, ValueTargets(s, target_ids), &f);
    } else {
      d.adopted = true;
    }
    if (roles.count(c_.vehicle_id)) {
      for (size_t i = 0; i < ids.size(); ++i) {
        auto it = roles.find(ids[i]);
        s.goals.push_back(it != roles.end()
                              ? it->second.goal
                              : Eigen::Vector2d(s.vehicles[i].x_m, s.vehicles[i].y_m));
        s.goal_pull.push_back(it != roles.end() ? c_.role_options.PullFor(it->second.role) : 0.0);
      }
      d.role = roles.at(c_.vehicle_id);
      d.team = static_cast<int>(f.vehicle.size());
      formation_ = f;
      // A higher-priority plan that did not arrive, and the plans the aircraft after this one
      // have yet to make: the last plan as far as it goes, then the pursuit of that aircraft's
      // own slot (it plans by the same rule), not straight flight.
      for (int i = 0; i < static_cast<int>(ids.size()); ++i) {
        if (i == me) continue;
        const int covered = CoveredSteps(ids[i], k);
        if (covered < c_.steps) ExtrapolateTowards(s, i, covered, s.goals[i], &start[i]);
      }
      for (const auto& [id, slot] : roles) d.result.formation.push_back({id, slot});
      for (size_t g = 0; g < f.sensors.size(); ++g) {
        d.result.shares.push_back(f.sensors[g]);
        d.result.shares.push_back(f.relays[g]);
      }
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  planning::PlanResult r;
  if (s.targets.empty()) {
    // Nothing to localise yet: hold a gentle orbit so the aircraft stays where it is.
    r.plan = start;
    r.plan[me].assign(static_cast<size_t>(c_.steps), 0.5 * s.vehicles[me].omega_max_rps);
  } else {
    planning::PlanResult initial;
    initial.plan = start;
    planning::GaOptions ga = c_.ga;
    ga.seed = Mix(Mix(c_.ga.seed, k), c_.vehicle_id);
    ga.max_seconds = wall_budget_s;
    r = planning::RefineBestResponse(s, initial, /*rounds=*/1, ga, {me});
    // Transit: when nothing in the horizon adds information (every target out of earshot, or
    // already localised), a plan that heads for the nearest target is as good as the optimum and
    // keeps the aircraft where its measurements will matter instead of wherever the flat
    // utility left it.
    planning::Plan transit = r.plan;
    transit[me] = PursuitRates(s, me);
    const double jt = planning::EvaluatePlan(s, transit);
    if (jt >= r.utility - std::max(1e-6, 1e-3 * std::abs(r.utility))) {
      r.plan = transit;
      r.utility = jt;
      d.why += d.why.empty() ? "transit" : ", transit";
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  PlanRecord& out = d.result;
  out.vehicle_id = c_.vehicle_id;
  out.epoch = k;
  out.start_ns = tk;
  out.dt_s = c_.step_s;
  out.start = {s.vehicles[me].x_m, s.vehicles[me].y_m, s.vehicles[me].psi_rad};
  out.speed_mps = s.vehicles[me].v0_mps;
  out.altitude_m = s.vehicles[me].z_m;
  out.omega_max_rps = s.vehicles[me].omega_max_rps;
  out.turn_rates = r.plan[me];
  for (double& u : out.turn_rates) u = std::clamp(u, -out.omega_max_rps, out.omega_max_rps);
  models::Pose2 pose = out.start;
  for (double u : out.turn_rates) {
    pose = models::UnicycleStep(pose, u, out.speed_mps, out.dt_s);
    out.predicted.push_back(pose);
  }
  // Never published non-finite (peers would refuse the plan); the decision says so.
  if (!std::isfinite(r.utility)) {
    r.utility = 0;
    d.why += d.why.empty() ? "non-finite utility" : ", non-finite utility";
  }
  out.utility = r.utility;
  out.planning_time_s = seconds;
  out.evaluations = static_cast<uint32_t>(r.evaluations);
  out.priority = static_cast<uint32_t>(p + 1);
  out.extrapolated = missing > 0;
  out.relay = d.team > 0 && d.role.role == planning::Role::kRelay;
  d.missing = missing;
  d.plan = true;
  last_planned_ = k;
  plans_[c_.vehicle_id] = out;
  return d;
}

}  // namespace meshsense::planner
