#include "services/console/console_core.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace meshsense::console {
namespace {

constexpr int64_t kS = 1'000'000'000;

msg::VehicleState Vehicle(uint32_t id, double x, double y) {
  msg::VehicleState v;
  v.vehicle_id(id);
  v.node_id(id);
  v.x_m(x);
  v.y_m(y);
  v.z_m(100);
  return v;
}

msg::ServiceHealth Health(uint32_t node, const std::string& service, double uptime,
                          uint64_t rejected = 0) {
  msg::ServiceHealth h;
  h.node_id(node);
  h.service(service);
  h.uptime_s(uptime);
  h.state(msg::STATE_OK);
  msg::Counter c;
  c.name("rejected");
  c.value(rejected);
  h.counters().push_back(c);
  return h;
}

msg::LinkStatus Link(uint32_t from, uint32_t to, double ratio) {
  msg::LinkStatus l;
  l.from_node(from);
  l.to_node(to);
  l.delivery_ratio(ratio);
  l.distance_m(100);
  return l;
}

const nlohmann::json* Row(const nlohmann::json& s, uint32_t node, const std::string& service) {
  for (const auto& h : s["health"])
    if (h["node"] == node && h["service"] == service) return &h;
  return nullptr;
}

TEST(ParseListen, AcceptsHostPortAndRefusesTheRest) {
  std::string err;
  auto a = ParseListen("127.0.0.1:8080", &err);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 8080);
  EXPECT_FALSE(a->AllInterfacesOrExternal());
  EXPECT_TRUE(ParseListen("localhost:1", &err));
  auto any = ParseListen("0.0.0.0:80", &err);
  ASSERT_TRUE(any);
  EXPECT_TRUE(any->AllInterfacesOrExternal());
  for (const char* bad :
       {"", "8080", ":8080", "127.0.0.1", "127.0.0.1:", "127.0.0.1:0", "127.0.0.1:65536",
        "127.0.0.1:80a", "example.org:80", "1.2.3:80", "127.0.0.1:123456"}) {
    err.clear();
    EXPECT_FALSE(ParseListen(bad, &err)) << bad;
    EXPECT_FALSE(err.empty()) << bad;
  }
}

TEST(TwoSigmaEllipse, AxesAndAngle) {
  const Ellipse d = TwoSigmaEllipse(100.0, 0.0, 25.0);  // sigma 10 m North, 5 m East
  EXPECT_NEAR(d.a_m, 20.0, 1e-9);
  EXPECT_NEAR(d.b_m, 10.0, 1e-9);
  EXPECT_NEAR(d.angle_rad, 0.0, 1e-12);
  // Elongated along North-East (45 degrees): variance 2 along it, 0 across.
  const Ellipse r = TwoSigmaEllipse(1.0, 1.0, 1.0);
  EXPECT_NEAR(r.a_m, 2.0 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(r.b_m, 0.0, 1e-6);
  EXPECT_NEAR(r.angle_rad, M_PI / 4, 1e-12);
}

TEST(ConsoleState, TrackKeepsSpacingAndIsThinnedWhenFull) {
  ConsoleOptions o;
  o.track_points = 16;
  o.track_spacing_m = 5.0;
  ConsoleState s(o);
  EXPECT_TRUE(s.OnVehicleState(Vehicle(1, 0, 0), kS));
  EXPECT_TRUE(s.OnVehicleState(Vehicle(1, 1, 0), kS));  // closer than 5 m: no new point
  auto j = s.Snapshot(kS);
  ASSERT_EQ(j["vehicles"].size(), 1u);
  EXPECT_EQ(j["vehicles"][0]["track"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["vehicles"][0]["x"].get<double>(), 1.0);
  for (int i = 1; i <= 100; ++i) s.OnVehicleState(Vehicle(1, 10.0 * i, 0), kS);
  j = s.Snapshot(kS);
  const auto& track = j["vehicles"][0]["track"];
  EXPECT_LE(track.size(), 16u);
  EXPECT_GE(track.size(), 8u);
  EXPECT_DOUBLE_EQ(track.back()[0].get<double>(), 1000.0);  // the newest point is kept
}

TEST(ConsoleState, MapsKeyedByRemoteIdsStayBoundedAndKeepTheNewest) {
  // A publisher cycling through ids (or hours of restarts) must not grow the console's state:
  // beyond 256 vehicles or services the one heard from longest ago is forgotten.
  ConsoleState s;
  for (uint32_t id = 1; id <= 2000; ++id) {
    const int64_t t = kS + static_cast<int64_t>(id) * 1000000;
    ASSERT_TRUE(s.OnVehicleState(Vehicle(id, 1.0 * id, 0), t));
    ASSERT_TRUE(s.OnHealth(Health(id, "ingest", 1.0), t));
  }
  const auto j = s.Snapshot(kS + 3000000000LL);
  EXPECT_EQ(j["vehicles"].size(), 256u);
  EXPECT_EQ(j["health"].size(), 256u);
  bool newest = false, oldest = false;
  for (const auto& v : j["vehicles"]) {
    newest = newest || v["x"].get<double>() == 2000.0;
    oldest = oldest || v["x"].get<double>() == 1.0;
  }
  EXPECT_TRUE(newest);
  EXPECT_FALSE(oldest);
}

TEST(ConsoleState, MalformedSamplesAreRefused) {
  ConsoleState s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(s.OnVehicleState(Vehicle(1, nan, 0), kS));
  msg::TargetEstimate e;
  e.mean()[0] = 1;
  e.covariance()[0] = -1;
  EXPECT_FALSE(s.OnEstimate(e, kS));
  EXPECT_FALSE(s.OnLinkStatus(Link(1, 0, 1.5), kS));
  EXPECT_FALSE(s.OnHealth(Health(1, "", 1.0), kS));
  msg::LinkModel m;
  m.width_m(0);
  EXPECT_FALSE(s.OnLinkModel(m, kS));
  EXPECT_EQ(s.accepted(), 0u);
  const auto j = s.Snapshot(kS);
  EXPECT_TRUE(j["vehicles"].empty());
  EXPECT_TRUE(j["health"].empty());
}

TEST(ConsoleState, SilentServiceTurnsStaleAndRestartsAreCounted) {
  ConsoleOptions o;
  o.stale_s = 2.0;
  ConsoleState s(o);
  s.OnHealth(Health(0, "fusion", 10.0), 1 * kS);
  s.OnHealth(Health(0, "linkmon", 10.0), 1 * kS);
  EXPECT_FALSE((*Row(s.Snapshot(2 * kS), 0, "fusion"))["stale"].get<bool>());
  s.OnHealth(Health(0, "linkmon", 12.9), 3 * kS);
  auto j = s.Snapshot(3 * kS + kS / 10);  // fusion silent 2.1 s
  EXPECT_TRUE((*Row(j, 0, "fusion"))["stale"].get<bool>());
  EXPECT_FALSE((*Row(j, 0, "linkmon"))["stale"].get<bool>());
  // Uptime going back: a new instance.
  s.OnHealth(Health(0, "fusion", 0.3), 4 * kS);
  j = s.Snapshot(4 * kS);
  EXPECT_FALSE((*Row(j, 0, "fusion"))["stale"].get<bool>());
  EXPECT_EQ((*Row(j, 0, "fusion"))["restarts"].get<int>(), 1);
  EXPECT_EQ((*Row(j, 0, "linkmon"))["restarts"].get<int>(), 0);
}

TEST(ConsoleState, ARestartedInstanceShowsNoChangeAcrossTheRestart) {
  ConsoleState s;
  s.OnHealth(Health(0, "fusion", 50.0, 40), 1 * kS);
  s.OnHealth(Health(0, "fusion", 0.2, 0), 2 * kS);  // counters start at zero again
  auto j = s.Snapshot(2 * kS);
  EXPECT_TRUE((*Row(j, 0, "fusion"))["moved"].empty());
  s.OnHealth(Health(0, "fusion", 1.2, 3), 3 * kS);
  j = s.Snapshot(3 * kS);
  ASSERT_EQ((*Row(j, 0, "fusion"))["moved"].size(), 1u);
  EXPECT_EQ((*Row(j, 0, "fusion"))["moved"][0]["delta"].get<int>(), 3);
}

// Over a lossy mesh a restarted aircraft service may be heard again only after its uptime has
// passed the old instance's: it is still a restart, told by its later start.
TEST(ConsoleState, ARestartFirstHeardLateIsStillARestart) {
  ConsoleState s;
  s.OnHealth(Health(2, "planner", 15.0), 15 * kS);  // started at 0, killed soon after
  s.OnHealth(Health(2, "planner", 40.0), 56 * kS);  // started at 16, first heard at 56
  EXPECT_EQ((*Row(s.Snapshot(56 * kS), 2, "planner"))["restarts"].get<int>(), 1);
  s.OnHealth(Health(2, "planner", 45.0), 61 * kS);
  EXPECT_EQ((*Row(s.Snapshot(61 * kS), 2, "planner"))["restarts"].get<int>(), 1);
}

TEST(ConsoleState, CountersThatMovedWithinTheWindow) {
  ConsoleOptions o;
  o.moved_window_s = 10.0;
  ConsoleState s(o);
  s.OnHealth(Health(2, "ingest", 1.0, 5), 1 * kS);
  s.OnHealth(Health(2, "ingest", 2.0, 7), 2 * kS);
  auto j = s.Snapshot(2 * kS);
  ASSERT_EQ((*Row(j, 2, "ingest"))["moved"].size(), 1u);
  EXPECT_EQ((*Row(j, 2, "ingest"))["moved"][0]["delta"].get<int>(), 2);
  EXPECT_EQ((*Row(j, 2, "ingest"))["moved"][0]["value"].get<int>(), 7);
  // 11 s later with no change: nothing moved in the last 10 s.
  s.OnHealth(Health(2, "ingest", 13.0, 7), 13 * kS);
  j = s.Snapshot(13 * kS);
  EXPECT_TRUE((*Row(j, 2, "ingest"))["moved"].empty());
}

TEST(ConsoleState, BestRouteRelaysThroughTheNearerAircraft) {
  ConsoleState s;
  s.OnVehicleState(Vehicle(1, 300, 0), kS);
  s.OnVehicleState(Vehicle(2, 900, 0), kS);
  s.OnLinkStatus(Link(1, 0, 0.9), kS);
  s.OnLinkStatus(Link(2, 0, 0.05), kS);
  s.OnLinkStatus(Link(2, 1, 0.8), kS);
  s.OnLinkStatus(Link(1, 2, 0.6), kS);  // measured both ways: the mean (0.7)
  const auto j = s.Snapshot(kS);
  const auto& routes = j["links"]["routes"];
  ASSERT_EQ(routes.size(), 2u);
  EXPECT_EQ(routes[1]["vehicle"], 2);
  EXPECT_EQ(routes[1]["route"], nlohmann::json::array({2, 1, 0}));
  EXPECT_EQ(routes[1]["hops"], 2);
  EXPECT_NEAR(routes[1]["beta"].get<double>(), 0.9 * 0.7, 1e-3);
  EXPECT_NEAR(routes[1]["direct"].get<double>(), 0.05, 1e-9);
  EXPECT_EQ(routes[0]["route"], nlohmann::json::array({1, 0}));
}

TEST(ConsoleState, EstimatesGiveEllipsesAndAShrinkingHistory) {
  ConsoleState s;
  for (int i = 0; i < 5; ++i) {
    msg::TargetEstimate e;
    e.emitter_id(3);
    e.estimator(msg::ESTIMATOR_UKF);
    e.stamp_ns((10 + i) * kS);
    e.mean()[0] = 250;
    e.mean()[1] = 260;
    const double var = 10000.0 / (1 + i);
    e.covariance()[0] = var;
    e.covariance()[5] = var;
    e.measurements(10 * i);
    s.OnEstimate(e, kS + i);
  }
  const auto j = s.Snapshot(2 * kS);
  ASSERT_EQ(j["emitters"].size(), 1u);
  const auto& live = j["emitters"][0]["live"];
  EXPECT_NEAR(live["a"].get<double>(), 2.0 * std::sqrt(2000.0), 0.1);
  ASSERT_EQ(live["history"].size(), 5u);
  EXPECT_DOUBLE_EQ(live["history"][0][0].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(live["history"][4][0].get<double>(), 4.0);
  EXPECT_GT(live["history"][0][1].get<double>(), live["history"][4][1].get<double>());
  EXPECT_FALSE(j["emitters"][0].contains("batch"));
}

TEST(ConsoleState, BaseFromConfigElseFromTheGroundHeartbeatAndPriorsListed) {
  ConsoleState heard;
  EXPECT_TRUE(heard.Snapshot(kS)["base"].is_null());
  msg::Heartbeat h;
  h.node_id(0);
  h.x_m(5);
  h.y_m(-3);
  h.z_m(2);
  heard.OnHeartbeat(h, kS);
  auto j = heard.Snapshot(kS);
  EXPECT_EQ(j["base"]["source"], "heartbeat");
  EXPECT_DOUBLE_EQ(j["base"]["x"].get<double>(), 5.0);

  ConsoleOptions o;
  o.base = std::array<double, 3>{1, 2, 3};
  o.priors = {{7, 100, 200, 300}};
  ConsoleState configured(o);
  configured.OnHeartbeat(h, kS);
  j = configured.Snapshot(kS);
  EXPECT_EQ(j["base"]["source"], "config");
  ASSERT_EQ(j["priors"].size(), 1u);
  EXPECT_EQ(j["priors"][0]["emitter_id"], 7);
  ASSERT_EQ(j["emitters"].size(), 1u);  // an emitter with only a prior is listed
}

TEST(ConsoleState, PendingChangeTimeIsTheOldestSinceTheLastSnapshot) {
  ConsoleState s;
  EXPECT_EQ(s.Snapshot(kS)["pending_since_ns"], 0);
  s.OnVehicleState(Vehicle(1, 0, 0), 5 * kS);
  s.OnVehicleState(Vehicle(1, 10, 0), 6 * kS);
  EXPECT_EQ(s.Snapshot(7 * kS)["pending_since_ns"], 5 * kS);
  EXPECT_EQ(s.Snapshot(8 * kS)["pending_since_ns"], 0);
}

}  // namespace
}  // namespace meshsense::console
