// What an epoch plans with (docs/planner.md): where each aircraft of the team starts (its plan,
// or its state, extrapolated), the targets (estimates, else the search priors) and the formation
// beyond the horizon. The epoch protocol itself is planner_core.cc.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <spdlog/spdlog.h>

#include "common/models/bearing.h"
#include "common/planning/planner.h"
#include "planner_core.h"

namespace meshsense::planner {

namespace {

constexpr double kNs = 1e9;

}  // namespace

bool PlannerCore::CommonPosition(uint32_t v, uint32_t k, double* x, double* y) const {
  auto p = plans_.find(v);
  auto s = states_.find(v);
  if (p != plans_.end() && p->second.epoch + 1 == k) {
    *x = p->second.start.x_m;
    *y = p->second.start.y_m;
  } else if (p != plans_.end()) {
    const auto pose = PoseAt(p->second, EpochStartNs(k > 0 ? k - 1 : 0));
    *x = pose.x_m;
    *y = pose.y_m;
  } else if (s != states_.end()) {
    *x = s->second.pose.x_m;
    *y = s->second.pose.y_m;
  } else {
    return false;
  }
  return true;
}

std::map<uint32_t, planning::RoleSlot> PlannerCore::Roles(
    uint32_t k, const std::vector<planning::TargetPrior>& targets,
    planning::Formation* formation) const {
  std::map<uint32_t, planning::RoleSlot> out;
  std::vector<uint32_t> team = Order(k);
  std::sort(team.begin(), team.end());  // the same indexing on every aircraft
  std::vector<planning::Vec3> positions;
  std::vector<uint32_t> ids;
  for (uint32_t v : team) {
    double x = 0, y = 0;
    if (!CommonPosition(v, k, &x, &y)) continue;
    positions.emplace_back(x, y, c_.altitude_m);
    ids.push_back(v);
  }
  *formation = planning::AssignRoles(c_.base, link_, positions, targets, c_.role_options,
                                     formation_.Empty() ? nullptr : &formation_);
  if (spdlog::should_log(spdlog::level::debug)) {
    std::string d;
    for (size_t g = 0; g < targets.size() && g < formation->sensors.size(); ++g)
      d += fmt::format(" | target {} at ({:.0f}, {:.0f}) worth {:.3f}: {} sensors, {} relays", g,
                       targets[g].mean[0], targets[g].mean[1],
                       planning::TargetValue(targets[g], c_.role_options), formation->sensors[g],
                       formation->relays[g]);
    spdlog::debug("epoch {}: formation worth {:.3f}{}", k, formation->value, d);
  }
  for (size_t i = 0; i < ids.size() && i < formation->vehicle.size(); ++i)
    out[ids[i]] = formation->vehicle[i];
  return out;
}

bool PlannerCore::AdoptFormation(uint32_t k, const std::vector<uint32_t>& order, int p,
                                 std::map<uint32_t, planning::RoleSlot>* roles,
                                 planning::Formation* formation) const {
  const PlanRecord* best = nullptr;
  for (int i = 0; i < p && i < static_cast<int>(order.size()); ++i) {
    auto it = plans_.find(order[i]);
    if (it == plans_.end() || it->second.formation.empty() || it->second.epoch + 2 < k) continue;
    if (!best || it->second.epoch > best->epoch) best = &it->second;
  }
  if (!best) return false;
  roles->clear();
  for (const auto& e : best->formation) (*roles)[e.vehicle_id] = e.slot;
  *formation = planning::Formation{};
  for (size_t i = 0; i + 1 < best->shares.size(); i += 2) {
    formation->sensors.push_back(best->shares[i]);
    formation->relays.push_back(best->shares[i + 1]);
  }
  // Indexed like Roles() (sorted vehicle ids), for the hysteresis of a later epoch.
  for (const auto& [id, slot] : *roles) formation->vehicle.push_back(slot);
  return true;
}

bool PlannerCore::StartOf(uint32_t v, uint32_t k, models::Pose2* pose, double* speed, double* z,
                          double* omega, std::vector<double>* rates, bool* extrapolated) const {
  const int64_t tk = EpochStartNs(k);
  auto st = states_.find(v);
  auto pl = plans_.find(v);
  const bool fresh_state = st != states_.end() &&
                           static_cast<double>(tk - st->second.stamp_ns) / kNs < c_.state_timeout_s;
  *extrapolated = false;
  *omega = c_.airframe.omega_max_rps;
  if (v == c_.vehicle_id) {
    if (st == states_.end()) return false;
    *speed = st->second.speed_mps > 1 ? st->second.speed_mps : c_.airframe.v0_mps;
    *z = st->second.z_m;
    *omega = c_.airframe.omega_max_rps;
    if (pl != plans_.end()) {
      // From the observed pose, flying the plan being flown, to the epoch start.
      *pose = PoseAt(pl->second, st->second.pose, st->second.stamp_ns, tk, *speed);
      *rates = ShiftedRates(pl->second, tk, c_.steps, c_.step_s);
    } else {
      *pose = models::UnicycleStep(st->second.pose, 0.0, *speed,
                                   static_cast<double>(tk - st->second.stamp_ns) / kNs);
      rates->assign(static_cast<size_t>(c_.steps), 0.0);
    }
    return true;
  }
  if (pl != plans_.end() && pl->second.epoch == k) {
    *pose = pl->second.start;
    *speed = pl->second.speed_mps;
    *z = pl->second.altitude_m;
    *omega = pl->second.omega_max_rps;
    *rates = ShiftedRates(pl->second, tk, c_.steps, c_.step_s);
    return true;
  }
  *extrapolated = true;
  const bool plan_covers =
      pl != plans_.end() &&
      tk < pl->second.start_ns +
               SecondsToNs(pl->second.dt_s * static_cast<double>(pl->second.turn_rates.size()));
  if (pl != plans_.end() && (plan_covers || !fresh_state)) {
    *pose = PoseAt(pl->second, tk);
    *speed = pl->second.speed_mps;
    *z = pl->second.altitude_m;
    *omega = pl->second.omega_max_rps;
    *rates = ShiftedRates(pl->second, tk, c_.steps, c_.step_s);
    return true;
  }
  if (fresh_state) {
    *speed = st->second.speed_mps > 1 ? st->second.speed_mps : c_.airframe.v0_mps;
    *z = st->second.z_m;
    *pose = models::UnicycleStep(st->second.pose, 0.0, *speed,
                                 static_cast<double>(tk - st->second.stamp_ns) / kNs);
    rates->assign(static_cast<size_t>(c_.steps), 0.0);
    return true;
  }
  return false;
}

bool PlannerCore::BuildScenario(uint32_t k, planning::Scenario* s, planning::Plan* start,
                                int* missing, std::string* error, std::vector<uint32_t>* ids,
                                int* me_index, std::vector<uint32_t>* target_ids) const {
  if (target_ids) target_ids->clear();
  const auto order = Order(k);
  const int p = Position(order);
  *missing = 0;
  if (p < 0) {
    *error = "vehicle not in the priority order";
    return false;
  }
  s->comm = c_.comm;
  s->link = link_;
  s->base = c_.base;
  s->dt_s = c_.step_s;
  s->steps = c_.steps;
  s->rssi_sigma_db = c_.rssi_sigma_db;
  s->listen_radius_m = c_.listen_radius_m;
  s->measurements_per_step = c_.measurements_per_step;
  s->vehicles.clear();
  s->targets.clear();
  s->goals.clear();
  s->goal_pull.clear();
  start->clear();
  if (ids) ids->clear();
  // The aircraft before this one, this one, and (with roles) the ones after it as anticipated:
  // their last plans, then the pursuit of their slots (Tick), so that a relay values what the
  // aircraft it relays for will deliver through it.
  const int last = c_.roles ? static_cast<int>(order.size()) - 1 : p;
  for (int i = 0; i <= last; ++i) {
    if (i > p && static_cast<int>(s->vehicles.size()) >= planning::kMaxVehicles) break;
    planning::VehicleState vs;
    models::Pose2 pose;
    std::vector<double> rates;
    bool extrapolated = false;
    if (!StartOf(order[i], k, &pose, &vs.v0_mps, &vs.z_m, &vs.omega_max_rps, &rates,
                 &extrapolated)) {
      if (order[i] == c_.vehicle_id) {
        *error = "no VehicleState of this vehicle yet";
        return false;
      }
      if (i < p) ++*missing;
      continue;
    }
    if (extrapolated && i < p) ++*missing;
    if (i == p && me_index) *me_index = static_cast<int>(s->vehicles.size());
    vs.x_m = pose.x_m;
    vs.y_m = pose.y_m;
    vs.psi_rad = pose.psi_rad;
    s->vehicles.push_back(vs);
    start->push_back(rates);
    if (ids) ids->push_back(order[i]);
  }
  std::set<uint32_t> planned;  // emitters with a usable estimate
  for (const auto& [id, by_kind] : estimates_) {
    const EstimateRecord* best = nullptr;
    auto ukf = by_kind.find(false);
    auto batch = by_kind.find(true);
    if (ukf != by_kind.end()) best = &ukf->second;
    if (batch != by_kind.end() &&
        (!best || static_cast<double>(best->stamp_ns - batch->second.stamp_ns) / kNs <=
                      c_.batch_preference_s))
      best = &batch->second;
    if (!best) continue;
    planning::TargetPrior t;
    t.sensor = planning::Sensor::kRssi;
    t.mean = best->mean;
    // Symmetric, with a floor under each variance: a well-determined batch estimate's kappa and
    // alpha variances can be so small that the Cholesky of the planner's information fails.
    t.cov = 0.5 * (best->cov + best->cov.transpose());
    t.cov.diagonal() += planning::Vec4(1e-2, 1e-2, 1e-9, 1e-9);
    planning::Scenario one = *s;
    one.targets = {t};
    if (!planning::Validate(one).empty()) continue;  // a broken estimate is not planned on
    planned.insert(id);
    if (static_cast<int>(s->targets.size()) < planning::kMaxTargets) {
      s->targets.push_back(t);
      if (target_ids) target_ids->push_back(id);
    }
  }
  for (const auto& sp : c_.search) {
    if (planned.count(sp.emitter_id)) continue;
    if (static_cast<int>(s->targets.size()) < planning::kMaxTargets) {
      s->targets.push_back(sp.prior);
      if (target_ids) target_ids->push_back(0);
    }
  }
  // Plan to be within earshot of where the emitter probably is, not just of its mean: the
  // radius shrinks by listen_margin_sigmas of the least certain target's position (at least to a
  // quarter of it), so a vague search prior draws the aircraft in instead of to its rim.
  if (c_.listen_radius_m > 0 && c_.listen_margin_sigmas > 0) {
    double sigma = 0;
    for (const auto& t : s->targets)
      sigma = std::max(sigma, std::sqrt(std::max(0.0, 0.5 * (t.cov(0, 0) + t.cov(1, 1)))));
    s->listen_radius_m =
        std::max(0.25 * c_.listen_radius_m, c_.listen_radius_m - c_.listen_margin_sigmas * sigma);
  }
  const std::string v = planning::Validate(*s);
  if (!v.empty() && !s->targets.empty()) {
    *error = v;
    return false;
  }
  return true;
}

namespace {

// Pure pursuit of `goal` from `pose` for steps [from, rates->size()) of `rates`.
void PursueFrom(models::Pose2 pose, double v0, double omega_max, const Eigen::Vector2d& goal,
                double dt_s, size_t from, std::vector<double>* rates) {
  for (size_t t = from; t < rates->size(); ++t) {
    const double want = std::atan2(goal.y() - pose.y_m, goal.x() - pose.x_m);
    const double err = models::WrapAngle(want - pose.psi_rad);
    (*rates)[t] = std::clamp(err / dt_s, -omega_max, omega_max);
    pose = models::UnicycleStep(pose, (*rates)[t], v0, dt_s);
  }
}

}  // namespace

std::vector<planning::TargetPrior> PlannerCore::ValueTargets(
    const planning::Scenario& s, const std::vector<uint32_t>& target_ids) const {
  std::vector<planning::TargetPrior> out = s.targets;
  for (size_t g = 0; g < out.size() && g < target_ids.size(); ++g) {
    auto it = estimates_.find(target_ids[g]);
    if (target_ids[g] == 0 || it == estimates_.end()) continue;
    int64_t newest = 0;
    for (const auto& [batch, e] : it->second) newest = std::max(newest, e.stamp_ns);
    for (const auto& [batch, e] : it->second) {
      if (static_cast<double>(newest - e.stamp_ns) / kNs > c_.value_staleness_s) continue;
      const Eigen::Matrix2d p = e.cov.topLeftCorner<2, 2>();
      if (p.allFinite() && p.trace() > out[g].cov.topLeftCorner<2, 2>().trace())
        out[g].cov.topLeftCorner<2, 2>() = 0.5 * (p + p.transpose());
    }
  }
  return out;
}

std::vector<double> PlannerCore::PursuitRates(const planning::Scenario& s, int me) const {
  const planning::VehicleState& v = s.vehicles[me];
  const models::Pose2 pose{v.x_m, v.y_m, v.psi_rad};
  // This vehicle's formation slot, else the nearest target still unknown (planning::ApproachGoals),
  // from where the aircraft starts.
  Eigen::Vector2d goal(pose.x_m, pose.y_m);
  double best = std::numeric_limits<double>::infinity();
  const auto goals = me < static_cast<int>(s.goals.size())
                         ? std::vector<Eigen::Vector2d>{s.goals[me]}
                         : planning::ApproachGoals(s, c_.ga.approach_min_sigma_m, 0);
  for (const auto& g : goals) {
    const double d = std::hypot(g.x() - pose.x_m, g.y() - pose.y_m);
    if (d < best) {
      best = d;
      goal = g;
    }
  }
  std::vector<double> u(static_cast<size_t>(s.steps), 0.0);
  PursueFrom(pose, v.v0_mps, v.omega_max_rps, goal, s.dt_s, 0, &u);
  return u;
}

int PlannerCore::CoveredSteps(uint32_t v, uint32_t k) const {
  auto pl = plans_.find(v);
  if (pl == plans_.end()) return 0;
  if (pl->second.epoch == k) return c_.steps;
  const double end_s = static_cast<double>(pl->second.start_ns - EpochStartNs(k)) / kNs +
                       pl->second.dt_s * static_cast<double>(pl->second.turn_rates.size());
  return std::clamp(static_cast<int>(std::floor(end_s / c_.step_s + 0.5)), 0, c_.steps);
}

void PlannerCore::ExtrapolateTowards(const planning::Scenario& s, int i, int covered,
                                     const Eigen::Vector2d& goal,
                                     std::vector<double>* rates) const {
  const planning::VehicleState& v = s.vehicles[i];
  models::Pose2 pose{v.x_m, v.y_m, v.psi_rad};
  for (int t = 0; t < covered && t < static_cast<int>(rates->size()); ++t)
    pose = models::UnicycleStep(pose, (*rates)[t], v.v0_mps, s.dt_s);
  PursueFrom(pose, v.v0_mps, v.omega_max_rps, goal, s.dt_s, static_cast<size_t>(covered), rates);
}

}  // namespace meshsense::planner
