#pragma once
// Real meshsense-sim and meshsense-gateway processes on a DDS domain of their own: scenario and
// config files, READY via NotifySocket, the sim clock followed from SimClock samples, the truth
// log read back for analysis. Tests synchronise on events (READY, topic samples, process exit),
// never on sleeps, and assert on sim-time quantities.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/util/clock.h"
#include "tests/support/process.h"

namespace meshsense::testing {

/// A DDS domain unlikely to be shared with another test running at the same time.
uint32_t GatewayTestDomain();

/// One line of the truth log.
struct TruthState {
  int64_t t_ns = 0;
  double x = 0, y = 0, z = 0, psi = 0, u = 0;
  std::string mode;
};
struct ModeChange {
  int64_t t_ns = 0;
  uint32_t aircraft = 0;
  std::string from, to, why;
  int64_t last_setpoint_ns = 0;
};
struct TruthLog {
  int64_t start_ns = 0;
  std::vector<TruthState> states;  ///< aircraft 1's
  std::vector<ModeChange> modes;
  bool summary = false;
  uint64_t receiver_lines = 0;
  static TruthLog Read(const std::string& path, uint32_t aircraft = 1);
  /// Aircraft state interpolated at t (linear between 10 Hz samples).
  std::optional<TruthState> At(int64_t t_ns) const;
};

/// Radius and centre of the least-squares circle through points (Kasa fit).
struct Circle {
  double cx = 0, cy = 0, r = 0, rms_residual = 0;
};
Circle FitCircle(const std::vector<std::pair<double, double>>& pts);

msg::Plan MakePlan(uint32_t vehicle, uint32_t epoch, int64_t start_ns, double dt,
                   const std::vector<double>& rates);

class SimHarness {
 public:
  explicit SimHarness(const std::string& tag);
  ~SimHarness();

  /// Writes the scenario and starts the sim; waits for READY.
  void StartSim(const std::string& scenario_yaml, double speed, double duration_s);
  /// Starts a gateway for aircraft 1 (on `protocol`: serial | udp | can) with the gateway:
  /// section the sim wrote to endpoints.json; waits for READY.
  void StartGateway(const std::string& protocol);
  void KillGateway();
  /// Waits for the sim to finish its duration; its exit status.
  std::optional<int> WaitSim(double timeout_s);

  /// Sim time as followed from SimClock samples (0 before the first).
  int64_t SimNow() const { return clock_.Valid() ? clock_.NowNs() : 0; }
  /// Blocks until the next SimClock sample (or timeout); true if one arrived.
  bool NextClockSample(double timeout_s);
  /// Blocks until sim time reaches t_ns (false after timeout_s of wall time).
  bool WaitSimTime(int64_t t_ns, double timeout_s);
  /// Blocks until the gateway publishes a VehicleState matching pred (false after timeout).
  template <class Pred>
  bool WaitState(Pred&& pred, double timeout_s, msg::VehicleState* out = nullptr) {
    const double deadline = NowS() + timeout_s;
    while (NowS() < deadline) {
      msg::VehicleState s;
      while (states_.Take(s)) {
        last_state_ = s;
        if (pred(s)) {
          if (out) *out = s;
          return true;
        }
      }
      states_waiter_.Wait(0.2);
    }
    return false;
  }
  void Publish(const msg::Plan& p) { plans_.Write(p); }
  TruthLog Truth() const { return TruthLog::Read(truth_path()); }
  std::string truth_path() const { return run_dir + "/truth.jsonl"; }
  std::string Diagnostics() const;

  std::string dir, run_dir;
  uint32_t domain;
  std::unique_ptr<Process> sim, gateway;
  std::optional<msg::VehicleState> last_state_;

 private:
  std::string CommonYaml() const;
  NotifySocket sim_notify_;
  std::unique_ptr<NotifySocket> gw_notify_;
  dds::Participant participant_;
  dds::Writer<msg::Plan> plans_;
  dds::Reader<msg::VehicleState> states_;
  dds::Reader<msg::SimClock> clock_reader_;
  dds::Waiter states_waiter_, clock_waiter_;
  FollowedClock clock_;
};

}  // namespace meshsense::testing
