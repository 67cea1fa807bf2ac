#pragma once
/// meshsense-sim's process: the World on a physics thread paced to wall time by the speed factor,
/// one emulated autopilot endpoint per aircraft on the gateway's own transport (pseudo-terminal,
/// UDP on loopback, or a Unix seqpacket socket carrying CAN frames), one receiver
/// pseudo-terminal per aircraft, SimClock at ~20 Hz (wall), the SimTruth topic and a JSON-lines
/// truth log. docs/scenarios.md describes the run directory.

#include <netinet/in.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/autopilot/channel.h"
#include "common/dds/endpoint.h"
#include "common/service/service.h"
#include "services/sim/autopilot_server.h"
#include "services/sim/world.h"

namespace meshsense::sim {

/// Command-line flags (override the `sim:` config section).
struct SimFlags {
  std::string scenario;
  double speed = 0;  ///< 0: config / 1
  std::string run_dir;
  double duration_s = 0;  ///< 0: the scenario's
  int64_t seed = -1;      ///< -1: the scenario's
  int64_t start_ns = 0;   ///< 0: now, whole seconds
  std::string truth_log;
  /// Emulated receivers fall silent after this many sim seconds (< 0: never). A mission uses it to
  /// end the flight's measurements while the clock keeps running for backfill.
  double receivers_off_after_s = -1;
  /// Address the emulated UDP autopilots bind to (another namespace's gateway cannot reach the
  /// simulator's loopback).
  std::string udp_host = "127.0.0.1";
  /// If set: the clock stays at the start (published, not running) until this file exists, so a
  /// launcher can start the flight once every service is up.
  std::string hold_until;
};

/// Topic name of the simulator's ground truth (VehicleState samples; mode is the emulated
/// autopilot's).
inline constexpr const char* kSimTruthTopic = "SimTruth";

class SimNode final : public Node {
 public:
  SimNode(Service& s, const SimFlags& flags);
  ~SimNode() override;
  void Shutdown() override;

 private:
  struct Endpoint;
  void SetUpEndpoint(Endpoint& e);
  void WriteEndpoints();
  void Run();
  void Poll(int64_t timeout_ns);
  void ReadAutopilot(Endpoint& e);
  void SendBytes(Endpoint& e, const std::vector<uint8_t>& bytes);
  void SendFrames(Endpoint& e, const std::vector<protocol::can::CanFrame>& frames);
  void AfterStep();
  void PublishClock(bool running);
  void PublishTruth(size_t i);
  void LogJson(const std::string& line);
  void Finish();

  Service& s_;
  SimFlags flags_;
  Scenario scenario_;
  double speed_ = 1;
  std::string run_dir_, truth_path_;
  std::unique_ptr<World> world_;
  protocol::LocalFrame frame_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  dds::Writer<msg::SimClock> clock_writer_;
  std::unique_ptr<dds::Writer<msg::VehicleState>> truth_writer_;  // null: not published
  FILE* truth_ = nullptr;

  int64_t anchor_steady_ns_ = 0, anchor_sim_ns_ = 0;
  int64_t next_telemetry_ns_ = 0, next_heartbeat_ns_ = 0, next_truth_ns_ = 0, next_links_ns_ = 0;
  int64_t next_clock_steady_ns_ = 0;
  uint64_t steps_ = 0, slips_ = 0;
  bool finished_ = false;

  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace meshsense::sim
