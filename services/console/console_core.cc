#include "services/console/console_core.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "common/models/link.h"

namespace meshsense::console {

using json = nlohmann::json;

namespace {

bool Finite(std::initializer_list<double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

/// Halves a buffer (every other element, the newest kept) once it holds `cap` elements.
template <class T>
void Thin(std::vector<T>* v, size_t cap) {
  if (v->size() < cap) return;
  std::vector<T> kept;
  kept.reserve(cap / 2 + 1);
  for (size_t i = v->size() % 2 == 0 ? 1 : 0; i < v->size(); i += 2) kept.push_back((*v)[i]);
  v->swap(kept);
}

// Every map keyed by a remote id is bounded: a new key beyond kMaxEntities evicts the entry heard
// from longest ago (docs/operations.md, "Bounded for hours").
constexpr size_t kMaxEntities = 256;
template <class Map, class Rx>
void MakeRoom(Map* m, const typename Map::key_type& key, Rx rx_of) {
  if (m->size() < kMaxEntities || m->count(key)) return;
  auto oldest = m->begin();
  for (auto it = m->begin(); it != m->end(); ++it)
    if (rx_of(it->second) < rx_of(oldest->second)) oldest = it;
  m->erase(oldest);
}
const auto kRx = [](const auto& v) { return v.rx_ns; };

}  // namespace

bool ListenAddress::AllInterfacesOrExternal() const {
  if (host == "localhost") return false;
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1) return true;
  return (ntohl(a.s_addr) >> 24) != 127;
}

std::optional<ListenAddress> ParseListen(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<ListenAddress> {
    if (error) *error = "'" + text + "' is not HOST:PORT (" + why + ")";
    return std::nullopt;
  };
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return fail("expected e.g. 127.0.0.1:8080");
  ListenAddress a;
  a.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return fail("the port must be a number");
  a.port = std::stoi(port);
  if (a.port < 1 || a.port > 65535) return fail("the port must be in 1..65535");
  in_addr addr{};
  if (a.host != "localhost" && inet_pton(AF_INET, a.host.c_str(), &addr) != 1)
    return fail("the host must be an IPv4 address or localhost");
  return a;
}

Ellipse TwoSigmaEllipse(double xx, double xy, double yy) {
  // Eigenvalues of the symmetric 2x2 matrix in closed form.
  const double mean = 0.5 * (xx + yy);
  const double d = std::sqrt(std::max(0.0, 0.25 * (xx - yy) * (xx - yy) + xy * xy));
  const double l1 = std::max(0.0, mean + d), l2 = std::max(0.0, mean - d);
  Ellipse e;
  e.a_m = 2.0 * std::sqrt(l1);
  e.b_m = 2.0 * std::sqrt(l2);
  // Major axis direction (x North, y East): angle from North towards East.
  e.angle_rad = 0.5 * std::atan2(2.0 * xy, xx - yy);
  return e;
}

ConsoleState::ConsoleState(ConsoleOptions options) : o_(std::move(options)) {
  o_.track_points = std::max<size_t>(o_.track_points, 4);
  o_.history_points = std::max<size_t>(o_.history_points, 4);
}

void ConsoleState::Changed(int64_t rx_ns) {
  ++accepted_;
  if (pending_since_ns_ == 0 || rx_ns < pending_since_ns_) pending_since_ns_ = rx_ns;
}

bool ConsoleState::OnVehicleState(const msg::VehicleState& v, int64_t rx_ns) {
  if (!Finite({v.x_m(), v.y_m(), v.z_m(), v.psi_rad(), v.speed_mps()})) return false;
  MakeRoom(&vehicles_, v.vehicle_id(), kRx);
  Vehicle& s = vehicles_[v.vehicle_id()];
  s.last = v;
  s.rx_ns = rx_ns;
  if (s.track.empty() || std::hypot(v.x_m() - s.track.back().first,
                                    v.y_m() - s.track.back().second) >= o_.track_spacing_m) {
    Thin(&s.track, o_.track_points);
    s.track.emplace_back(v.x_m(), v.y_m());
  }
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnPlan(const msg::Plan& p, int64_t rx_ns) {
  if (!Finite({p.x0_m(), p.y0_m(), p.psi0_rad(), p.utility()})) return false;
  for (const auto& q : p.predicted())
    if (!Finite({q.x_m(), q.y_m()})) return false;
  MakeRoom(&plans_, p.vehicle_id(), kRx);
  auto& s = plans_[p.vehicle_id()];
  s.last = p;
  s.rx_ns = rx_ns;
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnEstimate(const msg::TargetEstimate& e, int64_t rx_ns) {
  const auto& c = e.covariance();
  if (!Finite({e.mean()[0], e.mean()[1], c[0], c[1], c[4], c[5]}) || c[0] < 0 || c[5] < 0)
    return false;
  const std::pair<uint32_t, int> key{e.emitter_id(), static_cast<int>(e.estimator())};
  MakeRoom(&estimates_, key, kRx);
  auto& s = estimates_[key];
  s.last = e;
  s.rx_ns = rx_ns;
  const Ellipse el = TwoSigmaEllipse(c[0], 0.5 * (c[1] + c[4]), c[5]);
  if (s.history.empty() || e.stamp_ns() > s.history.back().first) {
    Thin(&s.history, o_.history_points);
    s.history.emplace_back(e.stamp_ns(), el.a_m);
  }
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnLinkStatus(const msg::LinkStatus& l, int64_t rx_ns) {
  if (!Finite({l.delivery_ratio(), l.distance_m()}) || l.delivery_ratio() < 0 ||
      l.delivery_ratio() > 1)
    return false;
  MakeRoom(&links_, {l.from_node(), l.to_node()}, kRx);
  links_[{l.from_node(), l.to_node()}] = {l, rx_ns};
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnLinkModel(const msg::LinkModel& m, int64_t rx_ns) {
  if (!Finite({m.center_m(), m.width_m(), m.offset()}) || m.width_m() <= 0) return false;
  model_ = {m, rx_ns};
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnHeartbeat(const msg::Heartbeat& h, int64_t rx_ns) {
  if (!Finite({h.x_m(), h.y_m(), h.z_m()})) return false;
  MakeRoom(&heartbeats_, h.node_id(), kRx);
  heartbeats_[h.node_id()] = {h, rx_ns};
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnHealth(const msg::ServiceHealth& h, int64_t rx_ns) {
  const std::string service = h.service().to_string();
  if (service.empty() || !std::isfinite(h.uptime_s())) return false;
  MakeRoom(&health_, std::make_pair(h.node_id(), service), kRx);
  auto [it, fresh] = health_.try_emplace(std::make_pair(h.node_id(), service));
  HealthView& s = it->second;
  // A new instance (common/util/instance.h): another pid, uptime going back, or a later start
  // (a restart first heard after its uptime had passed the old instance's).
  if (s.instance.Update(h.pid(), h.uptime_s(), static_cast<double>(rx_ns) * 1e-9) && !fresh) {
    ++s.restarts;
    s.counters.clear();  // a new instance counts from zero: no change across the restart
  }
  s.last = h;
  s.rx_ns = rx_ns;
  const int64_t window_ns = static_cast<int64_t>(o_.moved_window_s * 1e9);
  for (const auto& c : h.counters()) {
    CounterHistory& ch = s.counters[c.name().to_string()];
    ch.value = c.value();
    ch.samples.emplace_back(rx_ns, c.value());
    // Keep one sample at or before the window's start, so the delta covers the whole window.
    while (ch.samples.size() > 2 && ch.samples[1].first <= rx_ns - window_ns)
      ch.samples.pop_front();
  }
  Changed(rx_ns);
  return true;
}

bool ConsoleState::OnDelivery(const msg::DeliveryReport& d, int64_t rx_ns) {
  MakeRoom(&delivery_, d.node_id(), [](const auto& v) { return v.second; });
  delivery_[d.node_id()] = {d, rx_ns};
  Changed(rx_ns);
  return true;
}

}  // namespace meshsense::console
