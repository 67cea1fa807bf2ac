#pragma once
/// The skeleton every meshsense service runs on.
///
///   int main(int argc, char** argv) {
///     return meshsense::ServiceMain(argc, argv, {"ingest", "RF receiver -> journal -> DDS"},
///                                   [](meshsense::Service& s) { return std::make_unique<Node>(s);
///                                   });
///   }
///
/// ServiceMain parses --config FILE, --node-id N, --help, --version (and the service's own flags),
/// loads and validates the YAML config, sets up logging, blocks SIGINT/SIGTERM (a signal thread
/// turns them into Loop::Stop()), creates the participant and the clock, lets the node wire itself
/// to the loop, rejects config keys nobody read, then runs the loop: ServiceHealth at 1 Hz,
/// sd_notify READY/WATCHDOG/STOPPING when NOTIFY_SOCKET is set. A bad config exits 2 with one line
/// naming the file, the key and what is wrong; any other start-up failure exits 1.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/dds/loop.h"
#include "common/dds/participant.h"
#include "common/service/health.h"
#include "common/util/clock.h"
#include "common/util/config.h"
#include "common/validate/validate.h"

namespace meshsense {

/// A service's node object; destroyed (endpoints first) before the participant.
class Node {
 public:
  virtual ~Node() = default;
  /// Called on the loop thread once after the loop stops, before destruction (flush journals...).
  virtual void Shutdown() {}
};

struct ServiceSpec {
  std::string name;     ///< short name: "ingest", "fusion", ...
  std::string summary;  ///< one line for --help
  /// Adds service-specific flags to the command line.
  std::function<void(CLI::App&)> flags;
  /// Whether the service needs a DDS participant (all services do; tests may not).
  bool dds = true;
};

class Service {
 public:
  Service(const ServiceSpec& spec, Config config, uint32_t node_id, std::string config_file);
  ~Service();

  const std::string& name() const { return spec_.name; }
  uint32_t node_id() const { return node_id_; }
  /// The whole config file (common keys at the top level).
  const Config& config() const { return config_; }
  /// This service's own section (`<name>:`).
  const Config& section() const { return section_; }
  const std::string& config_file() const { return config_file_; }
  dds::Participant& participant();
  const Clock& clock() const { return *clock_; }
  Health& health() { return health_; }
  /// What a DDS input may hold (common/validate): the mission's vehicle ids come from the
  /// top-level `vehicles:` list (empty: any id 1..254).
  const validate::Limits& limits() const { return limits_; }
  /// Identity bound to payload (docs/topics.md, "Who may publish what"): true when a sample's
  /// writer (dds::Reader::WriterNode) speaks for node `entitled` (the vehicle id of a per-vehicle
  /// sample, a heartbeat's node id, 0 for the ground station's requests); otherwise counts
  /// `rejected_foreign`, logs (rate-limited) and returns false. `check_identity: false` at the top
  /// of the config turns the check off (counted nowhere then).
  bool Entitled(uint32_t writer_node, uint32_t entitled, const char* topic);
  /// The clock's time for validating a sample's stamp (0 while a simulated clock is not valid).
  int64_t ValidationNowNs() const { return clock_->Valid() ? clock_->NowNs() : 0; }
  dds::Loop& loop() { return loop_; }
  /// Runs `gauge` on the health thread just before each ServiceHealth sample is filled (gauges
  /// read from DDS status, such as a reader's matched writers). Call before Start().
  void OnHealth(std::function<void(Health&)> gauge) {
    std::lock_guard<std::mutex> lock(gauges_mutex_);
    gauges_.push_back(std::move(gauge));
  }
  /// Forgets every gauge: ServiceMain calls it before the node that registered them goes (the
  /// health thread keeps reporting while the service stops, and a gauge reads the node).
  void DropGauges() {
    std::lock_guard<std::mutex> lock(gauges_mutex_);
    gauges_.clear();
  }

  /// Blocks (on the loop) until the clock is valid or the service is stopping; false if stopping
  /// or `timeout_s` of wall time passed. Only needed with `clock: sim`.
  bool WaitForClock(double timeout_s);

  /// Stops the service with exit status 1 (a thread it cannot run without failed: systemd or
  /// the mission's supervisor restarts it). Any thread.
  void Fail(const std::string& why);
  bool failed() const { return failed_.load(); }

  // Used by ServiceMain.
  void Start();
  void RunLoop();
  void Stop() { loop_.Stop(); }

 private:
  void HealthThread();

  ServiceSpec spec_;
  Config config_;
  Config section_;
  uint32_t node_id_;
  std::string config_file_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<Clock> clock_;
  Health health_;
  validate::Limits limits_;
  bool check_identity_ = true;
  dds::Loop loop_;
  std::thread health_thread_;
  std::atomic<bool> health_stop_{false};
  std::atomic<bool> failed_{false};
  double health_period_s_ = 1.0;
  std::mutex gauges_mutex_;  // gauges_ is read on the health thread
  std::vector<std::function<void(Health&)>> gauges_;
  int64_t started_steady_ns_ = 0;
  uint64_t watchdog_usec_ = 0;
};

/// Runs a service; returns the process exit code.
int ServiceMain(int argc, char** argv, const ServiceSpec& spec,
                const std::function<std::unique_ptr<Node>(Service&)>& make_node);

}  // namespace meshsense
