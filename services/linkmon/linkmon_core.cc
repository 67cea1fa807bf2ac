#include "services/linkmon/linkmon_core.h"

#include <vector>

#include <spdlog/spdlog.h>

namespace meshsense::linkmon {

LinkmonCore::LinkmonCore(LinkmonOptions options, Health& health)
    : o_(std::move(options)), health_(health) {
  health_.Counter("heartbeats_received");
  health_.Counter("heartbeats_lost");
  if (o_.fit) health_.Counter("fit_relayed_heartbeats");
}

bool LinkmonCore::CertainlyDirect(uint32_t node, int64_t now_ns) const {
  auto sender = heard_.find(node);
  if (sender == heard_.end()) return false;
  // Nodes: 0 this one, 1 the sender, then every other node heard within the window. A search
  // from the sender over hops shorter than the direct distance; reaching node 0 is a possible
  // relayed route.
  std::vector<Eigen::Vector3d> p = {Position(), sender->second.position};
  const int64_t window_ns = static_cast<int64_t>(o_.window_s * 1e9);
  for (const auto& [id, heard] : heard_)
    if (id != node && now_ns - heard.at_ns <= window_ns) p.push_back(heard.position);
  const double direct = (p[1] - p[0]).norm();
  std::vector<bool> seen(p.size(), false);
  std::vector<size_t> todo = {1};
  seen[1] = true;
  while (!todo.empty()) {
    const size_t a = todo.back();
    todo.pop_back();
    for (size_t b = 0; b < p.size(); ++b) {
      if (seen[b] || (a == 1 && b == 0) || (p[a] - p[b]).norm() >= direct) continue;
      if (b == 0) return false;
      seen[b] = true;
      todo.push_back(b);
    }
  }
  return true;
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
  Heard& heard = heard_[h.node_id()];
  heard.position = sender;
  heard.at_ns = now_ns;
  mesh::DeliveryTracker::TrialSink sink;
  // A heartbeat that came over relays says how the route delivers, not the link at its distance:
  // counted as a link observation, it flattens the fitted curve (relayed packets arriving from far
  // beyond one link's range). The route is not on the packet; which heartbeats are kept depends
  // on the positions at the arrivals, not on what the link delivered (docs/operations.md). The
  // heartbeats lost since the last arrival count with this one, so both arrivals must have
  // been certainly direct: a gap that began while the sender was relayed may hold losses of the
  // route, not of the link.
  if (o_.fit) {
    const bool direct = CertainlyDirect(h.node_id(), now_ns);
    bool& was_direct = heard.direct;
    const bool count = direct && (was_direct || it->second.received_total() == 0);
    was_direct = direct;
    if (count)
      sink = [this](double d, bool ok) { observations_.Add(d, ok); };
    else
      health_.Counter("fit_relayed_heartbeats").fetch_add(1);
  }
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
