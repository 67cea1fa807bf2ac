#pragma once
// Harness for the data-path integration tests: real meshsense-ingest and meshsense-fusion
// processes on a DDS domain of their own, a pseudo-terminal standing in for the RF receiver, a
// simulated flight (VehicleState at 20 Hz and RSSI lines of emitters at known positions), and
// watchers that synchronise on ServiceHealth counters and TargetEstimate samples with bounded
// waits instead of sleeping.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/io/sample_record.h"
#include "common/io/serial.h"
#include "tests/support/process.h"

namespace meshsense::testing {

using Counters = std::map<std::string, uint64_t>;
/// A counter's value (0 when the service has not created it).
inline uint64_t At(const Counters& c, const std::string& k) {
  auto it = c.find(k);
  return it == c.end() ? 0 : it->second;
}

/// A DDS domain unlikely to be shared with another test or engineer on this machine.
uint32_t PrivateDomain();

struct Emitter {
  uint32_t id;
  double x_m, y_m;
  double kappa = 11.5, alpha = 3.5;
};

/// The aircraft's simulated path (a circle, fast, so that geometry changes within seconds).
struct Path {
  double cx = 0, cy = 0, radius_m = 250, altitude_m = 100, speed_mps = 60;
  void At(double t_s, double* x, double* y, double* psi) const;
};

/// Publishes VehicleState and writes RSSI lines to a pseudo-terminal on its own thread.
class Flight {
 public:
  Flight(dds::Participant& p, uint32_t vehicle, std::vector<Emitter> emitters, double line_rate_hz,
         uint32_t seed = 1);
  ~Flight();
  /// The pseudo-terminal's slave is reached through this symlink (ingest's `device`).
  void Start(const std::string& device_link);
  void Stop();
  void SetWriting(bool on) { writing_.store(on); }
  /// Writes raw bytes to the receiver line now (from the calling thread).
  void WriteRaw(const std::string& bytes);
  /// Makes the device disappear (closing the pseudo-terminal) and, if `reappear`, come back as a
  /// new pseudo-terminal behind the same symlink.
  void Unplug();
  void Replug();
  uint64_t lines() const { return lines_.load(); }
  std::map<uint32_t, uint64_t> lines_per_emitter() const;
  const std::vector<Emitter>& emitters() const { return emitters_; }

 private:
  void Run();

  dds::Writer<msg::VehicleState> writer_;
  uint32_t vehicle_;
  std::vector<Emitter> emitters_;
  double line_rate_hz_;
  std::mt19937 rng_;
  Path path_;
  std::string link_;
  std::mutex pty_mutex_;
  std::unique_ptr<io::PseudoTerminal> pty_;
  std::atomic<bool> stop_{false}, writing_{true};
  std::atomic<uint64_t> lines_{0};
  mutable std::mutex count_mutex_;
  std::map<uint32_t, uint64_t> per_emitter_;
  double t0_s_ = 0;
  std::thread thread_;
};

/// Latest ServiceHealth counters per service name.
class HealthWatch {
 public:
  explicit HealthWatch(dds::Participant& p);
  /// Polls until pred(counters of `service`) holds; false after timeout_s.
  bool WaitFor(const std::string& service,
               const std::function<bool(const std::map<std::string, uint64_t>&)>& pred,
               double timeout_s);
  /// Waits for a fresh sample of `service` and returns its counters (empty on timeout).
  std::map<std::string, uint64_t> Fresh(const std::string& service, double timeout_s = 5);
  uint64_t Get(const std::string& service, const std::string& counter);

 private:
  void Poll(double wait_s);
  dds::Reader<msg::ServiceHealth> reader_;
  dds::Waiter waiter_;
  std::map<std::string, std::map<std::string, uint64_t>> latest_;
  std::map<std::string, uint64_t> generation_;
};

/// TargetEstimate samples, taken on a thread of its own as they arrive (the reader keeps only the
/// latest per emitter): the latest per (emitter, estimator) and the UKF history.
class EstimateWatch {
 public:
  explicit EstimateWatch(dds::Participant& p);
  ~EstimateWatch();
  bool WaitFor(const std::function<bool(EstimateWatch&)>& pred, double timeout_s);
  /// Copies (nullopt when none yet).
  std::optional<msg::TargetEstimate> Latest(uint32_t emitter, msg::Estimator e) const;
  std::vector<msg::TargetEstimate> History(uint32_t emitter) const;

 private:
  void Run();
  dds::Reader<msg::TargetEstimate> reader_;
  mutable std::mutex mutex_;
  std::map<std::pair<uint32_t, int>, msg::TargetEstimate> latest_;
  std::map<uint32_t, std::vector<msg::TargetEstimate>> history_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// A service process started with its config and waited for (READY=1).
class ServiceProcess {
 public:
  ServiceProcess(const std::string& name, const std::string& config);
  ~ServiceProcess();
  /// Starts (again); false if it did not report READY within timeout_s.
  bool Start(double timeout_s = 30);
  /// SIGTERM and wait; the exit status.
  int Stop(double timeout_s = 5);
  void Kill();
  bool Running() { return process_ && process_->Running(); }
  std::string Log() const;

 private:
  std::string name_, config_;
  std::unique_ptr<Process> process_;
  std::unique_ptr<NotifySocket> notify_;
  std::string logs_;
};

/// The `dds:` keys of node `node` with the mission PKI in `pki` (deploy/security/make-pki); empty
/// when `pki` is.
std::string SecurityYaml(const std::string& pki, uint32_t node);
/// Participant options of node `node` on `domain`, secured with `pki` unless it is empty.
dds::DdsOptions NodeOptions(uint32_t domain, uint32_t node, const std::string& pki = "");

/// Working directory, configs and processes of one test. With `pki`, every service and the rig's
/// participant (as node `rig_node`) run DDS Security with that mission PKI.
struct Rig {
  explicit Rig(const std::string& tag, const std::string& extra_ingest = "",
               const std::string& extra_fusion = "", const std::string& pki = "",
               uint32_t rig_node = 0);
  /// The common part of a node's config (domain, health period, security).
  std::string Common(uint32_t node) const;
  std::string dir, device, ingest_journal, fusion_journal, pki;
  uint32_t domain;
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<ServiceProcess> ingest, fusion;
};

/// Every record of a journal file (the owning process must have stopped).
std::vector<io::SampleRecord> ReadJournal(const std::string& path, uint32_t kind);

/// Position error of an estimate [m].
double PositionError(const msg::TargetEstimate& e, const Emitter& truth);

}  // namespace meshsense::testing
