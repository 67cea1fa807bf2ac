#include "services/sim/scenario.h"

#include <cctype>
#include <set>

namespace meshsense::sim {

namespace {

bool ValidMac(const std::string& m) {
  if (m.size() != 17) return false;
  for (size_t i = 0; i < m.size(); ++i) {
    if (i % 3 == 2) {
      if (m[i] != ':') return false;
    } else if (!std::isxdigit(static_cast<unsigned char>(m[i]))) {
      return false;
    }
  }
  return true;
}

}  // namespace

Scenario Scenario::FromConfig(const Config& c) {
  Scenario s;
  for (const char* other : {"mission", "planner", "fusion", "ingest", "linkmon", "gateway"})
    c.Skip(other);
  s.name = c.Get<std::string>("name", "unnamed");
  s.description = c.Get<std::string>("description", "");
  s.duration_s = c.GetInRange<double>("duration_s", 600.0, 0.1, 1e6);
  s.seed = c.Get<uint64_t>("seed", 1);

  const Config origin = c.Section("origin");
  s.origin.lat_deg = origin.GetInRange<double>("lat_deg", s.origin.lat_deg, -89.0, 89.0);
  s.origin.lon_deg = origin.GetInRange<double>("lon_deg", s.origin.lon_deg, -180.0, 180.0);
  s.origin.alt_m = origin.GetInRange<double>("alt_m", s.origin.alt_m, -500.0, 9000.0);

  const Config base = c.Section("base");
  s.base = {base.GetInRange<double>("x_m", 0.0, -1e5, 1e5),
            base.GetInRange<double>("y_m", 0.0, -1e5, 1e5),
            base.GetInRange<double>("z_m", 2.0, 0.0, 1000.0)};

  s.sigma_db = c.Section("noise").GetInRange<double>("sigma_db", 2.9, 0.0, 50.0);
  s.listen_radius_m = c.Section("receiver").GetInRange<double>("listen_radius_m", 800.0, 1.0, 1e5);

  const Config link = c.Section("link");
  s.link_model = link.GetChoice("model", "erfc", {"erfc", "disc", "perfect"});
  if (s.link_model == "erfc") {
    s.link = models::LinkModel::Erfc(link.GetInRange<double>("center_m", 461.0, 1.0, 1e5),
                                     link.GetInRange<double>("width_m", 195.0, 1.0, 1e5),
                                     link.GetInRange<double>("offset", 0.085, -1.0, 1.0));
  } else if (s.link_model == "disc") {
    s.link = models::LinkModel::Disc(link.GetInRange<double>("radius_m", 500.0, 0.0, 1e6));
  } else {
    s.link = models::LinkModel::Perfect();
  }

  const Config physics = c.Section("physics");
  s.physics_dt_s = physics.GetInRange<double>("dt_s", 0.01, 0.001, 0.1);
  s.telemetry_hz = physics.GetInRange<double>("telemetry_hz", 20.0, 1.0, 200.0);
  s.truth_hz = physics.GetInRange<double>("truth_hz", 10.0, 0.1, 200.0);

  const Config ap = c.Section("autopilot");
  s.autopilot.offboard_timeout_s = ap.GetInRange<double>("offboard_timeout_s", 1.0, 0.05, 60.0);
  s.autopilot.default_loiter_radius_m = ap.GetInRange<double>("loiter_radius_m", 0.0, 0.0, 10000.0);
  s.autopilot.roll_time_constant_s = ap.GetInRange<double>("roll_time_constant_s", 0.0, 0.0, 10.0);
  s.autopilot.climb_rate_mps = ap.GetInRange<double>("climb_rate_mps", 2.0, 0.1, 50.0);

  std::set<uint32_t> ids;
  const auto emitters = c.Sections("emitters");
  for (size_t i = 0; i < emitters.size(); ++i) {
    const Config& e = emitters[i];
    EmitterSpec m;
    m.id = e.GetInRange<uint32_t>("id", static_cast<uint32_t>(i + 1), 0, 0xFFFFFFFFu);
    if (!ids.insert(m.id).second) e.Fail("id", "repeats emitter id " + std::to_string(m.id));
    m.x_m = e.GetInRange<double>("x_m", 0.0, -1e5, 1e5);
    m.y_m = e.GetInRange<double>("y_m", 0.0, -1e5, 1e5);
    m.z_m = e.GetInRange<double>("z_m", 0.0, 0.0, 1000.0);
    m.kappa = e.GetInRange<double>("kappa", 11.5, -100.0, 100.0);
    m.alpha = e.GetInRange<double>("alpha", 3.5, 0.5, 10.0);
    m.beacon_hz = e.GetInRange<double>("beacon_hz", 5.0, 0.01, 100.0);
    m.wifi_mac = e.Get<std::string>("wifi_mac", "");
    if (!m.wifi_mac.empty() && !ValidMac(m.wifi_mac))
      e.Fail("wifi_mac", "must look like 02:00:00:00:00:07, got '" + m.wifi_mac + "'");
    s.emitters.push_back(m);
  }

  ids.clear();
  std::set<int> ports;
  const auto aircraft = c.Sections("aircraft");
  for (size_t i = 0; i < aircraft.size(); ++i) {
    const Config& a = aircraft[i];
    AircraftSpec m;
    m.id = a.GetInRange<uint32_t>("id", static_cast<uint32_t>(i + 1), 1, 255);
    if (!ids.insert(m.id).second) a.Fail("id", "repeats aircraft id " + std::to_string(m.id));
    const std::string airframe =
        a.GetChoice("airframe", "tempest", {"tempest", "skywalker-x8", "skywalker"});
    m.airframe = models::Airframe::ByName(airframe);
    m.x_m = a.GetInRange<double>("x_m", 0.0, -1e5, 1e5);
    m.y_m = a.GetInRange<double>("y_m", 0.0, -1e5, 1e5);
    m.psi_rad = a.GetInRange<double>("psi_deg", 0.0, -360.0, 360.0) * models::kDegToRad;
    m.altitude_m = a.GetInRange<double>("altitude_m", 100.0, 1.0, 5000.0);
    m.autopilot = a.GetChoice("autopilot", "serial", {"serial", "udp", "can"});
    m.udp_port = a.GetInRange<int>("udp_port", 0, 0, 65535);
    if (m.udp_port != 0 && !ports.insert(m.udp_port).second)
      a.Fail("udp_port", "repeats port " + std::to_string(m.udp_port));
    if (m.autopilot == "can" && m.id > 31) a.Fail("id", "must be 1..31 for the CAN frame set");
    m.priority = a.GetInRange<uint32_t>("priority", static_cast<uint32_t>(i + 1), 1, 255);
    const std::string mode = a.GetChoice("initial_mode", "cruise", {"cruise", "loiter"});
    m.initial_mode = mode == "loiter" ? ApState::kLoiter : ApState::kCruise;
    s.aircraft.push_back(m);
  }
  if (s.aircraft.empty()) s.aircraft.push_back(AircraftSpec{});
  return s;
}

Scenario Scenario::Load(const std::string& path) {
  const Config c = Config::Load(path);
  Scenario s = FromConfig(c);
  c.Finish();
  s.file = path;
  return s;
}

Scenario Scenario::Builtin() {
  Scenario s = FromConfig(Config::Empty("<builtin scenario>"));
  s.name = "builtin";
  EmitterSpec e;
  e.x_m = 300;
  e.y_m = 200;
  s.emitters.push_back(e);
  return s;
}

}  // namespace meshsense::sim
