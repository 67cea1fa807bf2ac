#include "services/linkmon/linkmon_core.h"

#include <spdlog/spdlog.h>

namespace meshsense::linkmon {

LinkmonCore::LinkmonCore(LinkmonOptions options, Health& health)
    : o_(std::move(options)), health_(health) {
  health_.Counter("heartbeats_received");
  health_.Counter("heartbeats_lost");
}

void LinkmonCore::OnHeartbeat(const msg::Heartbeat& h, int64_t now_ns) {
  if (h.node_id() == o_.node_id) return;  // our own
  if (const validate::Problem bad = validate::Check(h, o_.limits, now_ns)) {
    health_.Reject(bad.counter, bad.detail + ": dropped");
    return;
  }
  auto [it, fresh] = links_.try_emplace(h.node_id(), o_.window_s);
  if (fresh) spdlog::info("hearing node {}", h.node_id());
  const uint64_t lost_before = it->second.lost_total();
  const Eigen::Vector3d sender(h.x_m(), h.y_m(), h.z_m());
  mesh::DeliveryTracker::TrialSink sink;
  if (o_.fit) sink = [this](double d, bool ok) { observations_.Add(d, ok); };
  it->second.Receive(h.seq(), now_ns, sender, Position(), sink);
  health_.Counter("heartbeats_received").fetch_add(1);
  health_.Counter("heartbeats_lost").fetch_add(it->second.lost_total() - lost_before);
}

void LinkmonCore::OnVehicleState(const msg::VehicleState& v, int64_t now_ns) {
  if (const validate::Problem bad = validate::Check(v, o_.limits, now_ns)) {
    health_.Reject(bad.counter, bad.detail + ": dropped");
    return;
  }
  if (v.vehicle_id() != o_.vehicle_id) return;
  state_position_ = Eigen::Vector3d(v.x_m(), v.y_m(), v.z_m());
  have_state_ = true;
}

}  // namespace meshsense::linkmon
