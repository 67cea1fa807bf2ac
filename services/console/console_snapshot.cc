// The console's snapshot: what /api/state serves, built from the state the topics fed
// (docs/console.md).
#include <algorithm>
#include <cmath>
#include <set>

#include "common/models/link.h"
#include "services/console/console_core.h"

namespace meshsense::console {

using json = nlohmann::json;

namespace {

constexpr double kNs = 1e-9;

double AgeS(int64_t now_ns, int64_t rx_ns) {
  return std::max(0.0, static_cast<double>(now_ns - rx_ns) * kNs);
}

/// Rounds for the page (a frame is smaller and reads better): `digits` after the point.
double R(double v, int digits = 1) {
  const double f = std::pow(10.0, digits);
  return std::isfinite(v) ? std::round(v * f) / f : 0.0;
}

const char* StateName(msg::ServiceState s) {
  switch (s) {
    case msg::STATE_STARTING:
      return "starting";
    case msg::STATE_OK:
      return "ok";
    case msg::STATE_DEGRADED:
      return "degraded";
    case msg::STATE_STOPPING:
      return "stopping";
  }
  return "unknown";
}

const char* ModeName(msg::FlightMode m) {
  switch (m) {
    case msg::MODE_OFFBOARD:
      return "offboard";
    case msg::MODE_LOITER:
      return "loiter";
    case msg::MODE_FAILSAFE:
      return "failsafe";
    case msg::MODE_MANUAL:
      return "manual";
    default:
      return "unknown";
  }
}

const char* EstimatorName(int e) {
  switch (e) {
    case msg::ESTIMATOR_UKF:
      return "live";
    case msg::ESTIMATOR_BATCH:
      return "batch";
    case msg::ESTIMATOR_EKF:
      return "ekf";
    case msg::ESTIMATOR_PF:
      return "pf";
  }
  return "other";
}

}  // namespace

json ConsoleState::Routes(int64_t now_ns) const {
  // Nodes: the base (0) and every aircraft heard of, by VehicleState, heartbeat or link.
  std::set<uint32_t> ids = {0};
  for (const auto& [id, v] : vehicles_) ids.insert(id);
  for (const auto& [id, h] : heartbeats_) ids.insert(id);
  for (const auto& [k, l] : links_) ids.insert({k.first, k.second});
  std::vector<uint32_t> order(ids.begin(), ids.end());  // 0 first
  if (order.size() > static_cast<size_t>(models::RouteSolver::kMaxNodes))
    order.resize(models::RouteSolver::kMaxNodes);
  const int n = static_cast<int>(order.size());
  std::map<uint32_t, int> index;
  for (int i = 0; i < n; ++i) index[order[static_cast<size_t>(i)]] = i;
  // Measured delivery in each direction; a pair measured both ways gets the mean.
  std::vector<double> beta(static_cast<size_t>(n * n), 0.0), count(beta.size(), 0.0);
  for (const auto& [k, l] : links_) {
    auto a = index.find(k.first), b = index.find(k.second);
    if (a == index.end() || b == index.end() || a->second == b->second) continue;
    for (auto [i, j] : {std::pair{a->second, b->second}, std::pair{b->second, a->second}}) {
      beta[static_cast<size_t>(i * n + j)] += l.last.delivery_ratio();
      count[static_cast<size_t>(i * n + j)] += 1;
    }
  }
  for (size_t i = 0; i < beta.size(); ++i)
    if (count[i] > 0) beta[i] /= count[i];
  models::RouteSolver::Result r;
  models::RouteSolver::SolveMatrix(beta.data(), n, &r);
  json out = json::array();
  for (int i = 1; i < n; ++i) {
    json route = json::array();
    for (int hop : r.Route(i)) route.push_back(order[static_cast<size_t>(hop)]);
    const auto direct = links_.find({order[static_cast<size_t>(i)], 0});
    out.push_back(
        {{"vehicle", order[static_cast<size_t>(i)]},
         {"beta", R(r.beta[static_cast<size_t>(i)], 3)},
         {"hops", r.Hops(i)},
         {"route", route},
         {"direct", direct == links_.end() ? json(nullptr)
                                           : json(R(direct->second.last.delivery_ratio(), 3))},
         {"direct_age_s",
          direct == links_.end() ? json(nullptr) : json(R(AgeS(now_ns, direct->second.rx_ns)))}});
  }
  return out;
}

json ConsoleState::Snapshot(int64_t now_ns) {
  const double stale_s = o_.stale_s;
  json j;
  j["frame"] = ++frame_;
  j["stale_s"] = stale_s;
  j["pending_since_ns"] = pending_since_ns_;
  pending_since_ns_ = 0;

  // The base: configured, else where node 0's link monitor says it is.
  if (o_.base) {
    j["base"] = {
        {"x", (*o_.base)[0]}, {"y", (*o_.base)[1]}, {"z", (*o_.base)[2]}, {"source", "config"}};
  } else if (auto h = heartbeats_.find(0); h != heartbeats_.end()) {
    j["base"] = {{"x", R(h->second.last.x_m())},
                 {"y", R(h->second.last.y_m())},
                 {"z", R(h->second.last.z_m())},
                 {"source", "heartbeat"}};
  } else {
    j["base"] = nullptr;
  }

  json vehicles = json::array();
  for (const auto& [id, v] : vehicles_) {
    json track = json::array();
    for (const auto& [x, y] : v.track) track.push_back({R(x), R(y)});
    const msg::VehicleState& s = v.last;
    json jv = {{"id", id},
               {"x", R(s.x_m())},
               {"y", R(s.y_m())},
               {"z", R(s.z_m())},
               {"psi", R(s.psi_rad(), 3)},
               {"speed", R(s.speed_mps())},
               {"mode", ModeName(s.mode())},
               {"plan_epoch", s.plan_epoch()},
               {"age_s", R(AgeS(now_ns, v.rx_ns))},
               {"stale", AgeS(now_ns, v.rx_ns) > stale_s},
               {"track", track}};
    if (auto p = plans_.find(id); p != plans_.end()) {
      const msg::Plan& pl = p->second.last;
      json pts = json::array({{R(pl.x0_m()), R(pl.y0_m())}});
      for (const auto& q : pl.predicted()) pts.push_back({R(q.x_m()), R(q.y_m())});
      jv["plan"] = {{"epoch", pl.epoch()},
                    {"utility", R(pl.utility(), 3)},
                    {"priority", pl.priority()},
                    {"extrapolated", (pl.flags() & 1) != 0},
                    {"planning_ms", R(pl.planning_time_s() * 1e3)},
                    {"age_s", R(AgeS(now_ns, p->second.rx_ns))},
                    {"points", pts}};
    }
    vehicles.push_back(jv);
  }
  j["vehicles"] = vehicles;

  std::map<uint32_t, json> emitters;
  for (const auto& [key, e] : estimates_) {
    const auto& m = e.last.mean();
    const auto& c = e.last.covariance();
    const Ellipse el = TwoSigmaEllipse(c[0], 0.5 * (c[1] + c[4]), c[5]);
    json hist = json::array();
    const int64_t t0 = e.history.empty() ? 0 : e.history.front().first;
    for (const auto& [t, a] : e.history)
      hist.push_back({R(static_cast<double>(t - t0) * kNs), R(a)});
    json& je = emitters[key.first];
    je["id"] = key.first;
    je[EstimatorName(key.second)] = {{"x", R(m[0])},
                                     {"y", R(m[1])},
                                     {"kappa", R(m[2], 2)},
                                     {"alpha", R(m[3], 3)},
                                     {"a", R(el.a_m)},
                                     {"b", R(el.b_m)},
                                     {"angle", R(el.angle_rad, 4)},
                                     {"measurements", e.last.measurements()},
                                     {"late", e.last.late()},
                                     {"stamp_ns", e.last.stamp_ns()},
                                     {"age_s", R(AgeS(now_ns, e.rx_ns))},
                                     {"history_t0_ns", t0},
                                     {"history", hist}};
  }
  for (const auto& p : o_.priors) emitters[p.emitter_id]["id"] = p.emitter_id;
  j["emitters"] = json::array();
  for (auto& [id, e] : emitters) j["emitters"].push_back(std::move(e));

  j["priors"] = json::array();
  for (const auto& p : o_.priors)
    j["priors"].push_back(
        {{"emitter_id", p.emitter_id}, {"x", p.x_m}, {"y", p.y_m}, {"sigma", p.sigma_m}});

  json links;
  links["routes"] = Routes(now_ns);
  links["statuses"] = json::array();
  for (const auto& [k, l] : links_)
    links["statuses"].push_back({{"from", k.first},
                                 {"to", k.second},
                                 {"ratio", R(l.last.delivery_ratio(), 3)},
                                 {"distance", R(l.last.distance_m())},
                                 {"age_s", R(AgeS(now_ns, l.rx_ns))}});
  links["heartbeats"] = json::array();
  for (const auto& [node, h] : heartbeats_) {
    const auto at_ground = links_.find({node, 0});
    links["heartbeats"].push_back(
        {{"node", node},
         {"seq", h.last.seq()},
         {"age_s", R(AgeS(now_ns, h.rx_ns))},
         {"stale", AgeS(now_ns, h.rx_ns) > stale_s + h.last.period_ms() * 1e-3},
         {"delivery_at_ground", at_ground == links_.end()
                                    ? json(nullptr)
                                    : json(R(at_ground->second.last.delivery_ratio(), 3))}});
  }
  if (model_) {
    const msg::LinkModel& m = model_->first;
    links["model"] = {{"center_m", R(m.center_m())},
                      {"width_m", R(m.width_m())},
                      {"offset", R(m.offset(), 3)},
                      {"source", m.source() == msg::LINK_FITTED   ? "fitted"
                                 : m.source() == msg::LINK_BATMAN ? "batman"
                                                                  : "prior"},
                      {"observations", m.observations()},
                      {"age_s", R(AgeS(now_ns, model_->second))}};
  } else {
    links["model"] = nullptr;
  }
  j["links"] = links;

  j["delivery"] = json::array();
  for (const auto& [node, d] : delivery_)
    for (const auto& v : d.first.vehicles())
      j["delivery"].push_back({{"vehicle", v.vehicle_id()},
                               {"highest_seq", v.highest_seq()},
                               {"held", v.held()},
                               {"live", v.live()},
                               {"late", v.late()},
                               {"missing", v.missing()},
                               {"age_s", R(AgeS(now_ns, d.second))}});

  const int64_t window_ns = static_cast<int64_t>(o_.moved_window_s * 1e9);
  j["health"] = json::array();
  for (auto& [key, h] : health_) {
    json moved = json::array();
    for (auto& [name, c] : h.counters) {
      // The delta over the window ending now (samples older than the window's start dropped).
      while (c.samples.size() > 1 && c.samples[1].first <= now_ns - window_ns)
        c.samples.pop_front();
      const uint64_t before = c.samples.empty() ? c.value : c.samples.front().second;
      if (c.value != before)
        moved.push_back({{"name", name},
                         {"value", c.value},
                         {"delta", static_cast<int64_t>(c.value) - static_cast<int64_t>(before)}});
    }
    const double age = AgeS(now_ns, h.rx_ns);
    j["health"].push_back({{"node", key.first},
                           {"service", key.second},
                           {"state", StateName(h.last.state())},
                           {"detail", h.last.detail().to_string()},
                           {"uptime_s", R(h.last.uptime_s())},
                           {"restarts", h.restarts},
                           {"rss_mb", R(static_cast<double>(h.last.rss_bytes()) / 1048576.0)},
                           {"counters", h.counters.size()},
                           {"moved", moved},
                           {"age_s", R(age)},
                           {"stale", age > stale_s}});
  }
  return j;
}

}  // namespace meshsense::console
