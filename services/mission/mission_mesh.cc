#include "mission_internal.h"

namespace meshsense::mission {

void Mission::UpdateMesh(bool perfect) {
  if (!mesh_) return;
  // The truth link qualities between every pair of nodes (ground station first, then the
  // aircraft in the router's order); a partitioned node has none.
  const auto& ids = router_->nodes();
  const auto latest = obs_->LatestPositions();
  std::vector<mesh::MeshPosition> pos;
  for (uint32_t id : ids) {
    Eigen::Vector3d at = scenario_.base;
    if (id != 0) {
      for (const auto& a : scenario_.aircraft)
        if (a.id == id) at = Eigen::Vector3d(a.x_m, a.y_m, a.altitude_m);
      if (auto it = latest.find(id); it != latest.end()) at = it->second;
    }
    pos.push_back({id, at});
  }
  const int n = static_cast<int>(ids.size());
  Eigen::MatrixXd beta = mesh::LinkBetas(pos, scenario_.link);
  if (perfect || settings_.comm == "perfect")
    beta = Eigen::MatrixXd::Ones(n, n) - Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i)
    if (partitioned_ != 0 && ids[i] == partitioned_) beta.row(i).setZero(), beta.col(i).setZero();
  // Routes like B.A.T.M.A.N.'s from the link qualities (with hysteresis), installed as IP routes
  // in every namespace; each link drops 1 - beta of what crosses it.
  router_->Update(beta);
  std::map<uint32_t, std::map<uint32_t, uint32_t>> next_hop;
  std::map<std::pair<uint32_t, uint32_t>, double> drops;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      next_hop[ids[i]][ids[j]] = router_->NextHop(ids[i], ids[j]);
      if (beta(i, j) < 1.0) drops[{ids[i], ids[j]}] = 1.0 - beta(i, j);
    }
  netns::Mesh::Traffic traffic;
  try {
    mesh_->SetRoutes(next_hop);  // rewrites only what changed
    traffic = mesh_->SetLinkDrops(drops);
  } catch (const std::exception& e) {
    spdlog::warn("mesh update failed: {}", e.what());
  }
  // The log: the state from now on (route delivery, hops, links) and what crossed the mesh since
  // the previous entry (under that entry's state).
  json d = {{"t", static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9}};
  for (const auto& a : scenario_.aircraft) {
    const std::string v = std::to_string(a.id);
    d["beta"][v] = router_->RouteDelivery(a.id, 0);
    d["hops"][v] = router_->Hops(a.id, 0);
    d["route"][v] = router_->Route(a.id, 0);
    // The direct link alone (what the aircraft would have without relays).
    const int i = static_cast<int>(std::find(ids.begin(), ids.end(), a.id) - ids.begin());
    d["direct"][v] = beta(i, 0);
    if (auto s = traffic.sent.find({a.id, 0}); s != traffic.sent.end())
      d["e2e"][v] = {s->second, traffic.received[{a.id, 0}]};
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      d["links"][std::to_string(ids[i]) + "-" + std::to_string(ids[j])] = beta(i, j);
  for (const auto& [link, c] : traffic.links)
    if (c.accepted + c.dropped > 0)
      d["rx"][std::to_string(link.first) + ">" + std::to_string(link.second)] = {c.accepted,
                                                                                 c.dropped};
  d["route_changes"] = router_->changes();
  drops_log_.push_back(d);
}

}  // namespace meshsense::mission
