#pragma once
/// A simulated mission's world, from a scenario file (deploy/scenarios/*.yaml; docs/scenarios.md
/// is the reference): origin, base station, emitters, aircraft, truth link model, noise, duration,
/// seed. Every key has a default, so an empty file is one aircraft and one emitter.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/models/link.h"
#include "common/models/unicycle.h"
#include "common/protocol/geodetic.h"
#include "common/util/config.h"
#include "services/sim/emulated_autopilot.h"

namespace meshsense::sim {

struct EmitterSpec {
  uint32_t id = 1;
  double x_m = 0, y_m = 0, z_m = 0;  ///< on the ground unless told otherwise
  double kappa = 11.5;               ///< [dBm] at 1 m
  double alpha = 3.5;                ///< path-loss exponent
  double beacon_hz = 5.0;
  std::string wifi_mac;  ///< non-empty: a WiFi emitter ("<mac>,<dBm>" lines), else 433 MHz
};

struct AircraftSpec {
  uint32_t id = 1;
  models::Airframe airframe = models::Airframe::Tempest();
  double x_m = 0, y_m = 0, psi_rad = 0;
  double altitude_m = 100;
  std::string autopilot = "serial";  ///< serial | udp | can: the gateway's protocol/transport
  int udp_port = 0;                  ///< the emulated autopilot's UDP port (0: any free port)
  uint32_t priority = 1;             ///< planning order (1 first); for the planners, not the sim
  ApState initial_mode = ApState::kCruise;
};

struct Scenario {
  std::string name = "builtin";
  std::string description;
  std::string file;  ///< where it came from ("" for the built-in default)
  protocol::Geodetic origin = protocol::kDefaultOrigin;
  double duration_s = 600;
  uint64_t seed = 1;
  Eigen::Vector3d base{0, 0, 2};
  double sigma_db = 2.9;            ///< RSSI noise (Gaussian)
  double listen_radius_m = 800;     ///< receivers hear emitters within this 3-D range
  std::string link_model = "erfc";  ///< erfc | disc | perfect
  models::LinkModel link = models::LinkModel::Thesis();
  double physics_dt_s = 0.01;
  double telemetry_hz = 20;
  double truth_hz = 10;
  AutopilotSettings autopilot;
  std::vector<EmitterSpec> emitters;
  std::vector<AircraftSpec> aircraft;

  /// Reads a scenario mapping (validating every key it knows; the caller runs Finish()).
  /// Top-level sections of other programs (mission, planner, fusion, ingest, linkmon, gateway)
  /// are skipped.
  static Scenario FromConfig(const Config& root);
  /// Loads and fully validates a file; throws ConfigError naming the file and key.
  static Scenario Load(const std::string& path);
  /// One aircraft, one emitter: every default.
  static Scenario Builtin();
};

}  // namespace meshsense::sim
