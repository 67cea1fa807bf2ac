#include "services/planner/planner_inputs.h"

#include <algorithm>
#include <cmath>

namespace meshsense::planner {

PlanRecord FromMsg(const msg::Plan& m) {
  PlanRecord p;
  p.vehicle_id = m.vehicle_id();
  p.epoch = m.epoch();
  p.start_ns = m.start_ns();
  p.dt_s = m.dt_s();
  p.start = {m.x0_m(), m.y0_m(), m.psi0_rad()};
  p.speed_mps = m.speed_mps();
  p.altitude_m = m.altitude_m();
  p.turn_rates = m.turn_rates();
  for (const auto& q : m.predicted()) p.predicted.push_back({q.x_m(), q.y_m(), q.psi_rad()});
  p.utility = m.utility();
  p.priority = m.priority();
  p.extrapolated = (m.flags() & 1) != 0;
  p.relay = (m.flags() & 2) != 0;
  for (const auto& r : m.formation()) {
    PlanRecord::FormationEntry e;
    e.vehicle_id = r.vehicle_id();
    e.slot.role = r.role() == 1 ? planning::Role::kRelay : planning::Role::kSensor;
    e.slot.relay_index = r.relay_index();
    e.slot.target = r.target() == 0xff ? -1 : r.target();
    e.slot.goal = Eigen::Vector2d(r.goal_x_m(), r.goal_y_m());
    if (e.slot.goal.allFinite()) p.formation.push_back(e);
  }
  for (uint8_t x : m.formation_shares()) p.shares.push_back(x);
  double w = 0;
  for (double u : p.turn_rates) w = std::max(w, std::abs(u));
  p.omega_max_rps = std::max(w, 0.1);
  return p;
}

msg::Plan ToMsg(const PlanRecord& p, uint32_t node, int64_t stamp_ns) {
  msg::Plan m;
  m.vehicle_id(p.vehicle_id);
  m.stamp_ns(stamp_ns);
  m.node_id(node);
  m.epoch(p.epoch);
  m.start_ns(p.start_ns);
  m.dt_s(p.dt_s);
  m.x0_m(p.start.x_m);
  m.y0_m(p.start.y_m);
  m.psi0_rad(p.start.psi_rad);
  m.speed_mps(p.speed_mps);
  m.altitude_m(p.altitude_m);
  m.turn_rates(p.turn_rates);
  for (const auto& q : p.predicted) {
    msg::PlanPoint pt;
    pt.x_m(static_cast<float>(q.x_m));
    pt.y_m(static_cast<float>(q.y_m));
    pt.psi_rad(static_cast<float>(q.psi_rad));
    m.predicted().push_back(pt);
  }
  m.utility(p.utility);
  m.planning_time_s(p.planning_time_s);
  m.evaluations(p.evaluations);
  m.priority(p.priority);
  m.flags(static_cast<uint8_t>((p.extrapolated ? 1 : 0) | (p.relay ? 2 : 0)));
  for (const auto& e : p.formation) {
    if (m.formation().size() >= 16) break;
    msg::RoleAssignment r;
    r.vehicle_id(e.vehicle_id);
    r.role(e.slot.role == planning::Role::kRelay ? 1 : 0);
    r.relay_index(static_cast<uint8_t>(std::clamp(e.slot.relay_index, 0, 255)));
    r.target(static_cast<uint8_t>(e.slot.target < 0 ? 0xff : std::min(e.slot.target, 254)));
    r.goal_x_m(static_cast<float>(e.slot.goal.x()));
    r.goal_y_m(static_cast<float>(e.slot.goal.y()));
    m.formation().push_back(r);
  }
  for (int x : p.shares) {
    if (m.formation_shares().size() >= 16) break;
    m.formation_shares().push_back(static_cast<uint8_t>(std::clamp(x, 0, 255)));
  }
  return m;
}

template <class T>
bool PlannerInputs::Admit(const T& m, int64_t now_ns) {
  const validate::Problem p = validate::Check(m, limits_, now_ns);
  if (p) health_.Reject(p.counter, p.detail + ": dropped");
  return !p;
}

void PlannerInputs::OnVehicleState(const msg::VehicleState& v, int64_t now_ns) {
  if (!Admit(v, now_ns)) return;
  core_.OnVehicleState(v.vehicle_id(),
                       {v.stamp_ns(), {v.x_m(), v.y_m(), v.psi_rad()}, v.z_m(), v.speed_mps()});
}

void PlannerInputs::OnPlan(const msg::Plan& m, int64_t now_ns) {
  if (!Admit(m, now_ns)) return;
  core_.OnPlan(FromMsg(m));
}

void PlannerInputs::OnEstimate(const msg::TargetEstimate& e, int64_t now_ns) {
  if (!Admit(e, now_ns)) return;
  ++health_.Counter("estimates");
  Eigen::Vector4d mean;
  Eigen::Matrix4d cov;
  for (int i = 0; i < 4; ++i) mean[i] = e.mean()[i];
  for (int i = 0; i < 16; ++i) cov(i / 4, i % 4) = e.covariance()[i];
  core_.OnEstimate(e.emitter_id(),
                   {e.stamp_ns(), e.estimator() == msg::ESTIMATOR_BATCH, mean, cov});
}

void PlannerInputs::OnLinkModel(const msg::LinkModel& m, int64_t now_ns) {
  if (!use_link_model_ || !Admit(m, now_ns)) return;
  if (m.source() == msg::LINK_PRIOR) return;  // nothing fitted yet: keep the configured prior
  core_.OnLinkModel(models::LinkModel::Erfc(m.center_m(), m.width_m(), m.offset()));
}

}  // namespace meshsense::planner
