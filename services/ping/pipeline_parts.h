// The parts of meshsense-ping --pipeline (pipeline.cc): its child services, the sky it simulates,
// the observer of the estimates, the autopilot stand-in and the line maker.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>
#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/io/serial.h"
#include "common/models/rssi.h"
#include "common/process/notify_listener.h"
#include "common/process/spawn.h"
#include "common/util/clock.h"
#include "common/util/units.h"

namespace meshsense::ping::detail {

constexpr uint32_t kVehicle = 1;
// Fusion's per-emitter estimate rate limit here: with lines cycling over the emitters at the
// latency phase's rate, an emitter's next line comes later than this, so no line waits for it;
// in the throughput phase it keeps fusion from publishing an estimate per measurement.
constexpr double kEstimateIntervalS = 0.001;

inline std::string BinDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "build/bin";
  buf[n] = 0;
  return std::filesystem::path(buf).parent_path().string();
}

// A child service with its output in files, READY=1 awaited over a notify socket.
class Child {
 public:
  Child(const std::string& binary, const std::string& config, const std::string& dir,
        const std::string& name)
      : log_(dir + "/" + name + ".log"), notify_(dir + "/" + name + ".notify") {
    process::SpawnOptions o;
    o.env["NOTIFY_SOCKET"] = notify_.path();
    o.stdout_path = o.stderr_path = log_;
    pid_ = process::Spawn({binary, "--config", config}, o);
  }
  ~Child() { Stop(); }
  bool WaitReady(double timeout_s) {
    const int64_t deadline = SteadyNowNs() + static_cast<int64_t>(timeout_s * 1e9);
    while (SteadyNowNs() < deadline) {
      if (notify_.WaitFor("READY=1", 0.1)) return true;
      if (process::WaitExit(pid_, 0)) {  // it exited before it was ready
        pid_ = -1;
        return false;
      }
    }
    return false;
  }
  void Stop() {
    process::Terminate(pid_, 5.0);
    pid_ = -1;
  }
  /// CPU time the process used so far [s] (user + system).
  double CpuSeconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) return 0;
    std::istringstream rest(stat.substr(close + 2));
    std::string field;
    double utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14) utime = std::stod(field);
      if (i == 15) stime = std::stod(field);
    }
    return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  std::string Tail() const {
    std::ifstream in(log_);
    std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return all.size() > 2000 ? all.substr(all.size() - 2000) : all;
  }

 private:
  pid_t pid_ = -1;
  std::string log_;
  NotifyListener notify_;
};

// The simulated aircraft: a slow circle; the lines' RSSI follows the model along it.
struct Sky {
  std::vector<models::Vec4> emitters;
  explicit Sky(int n) {
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      emitters.emplace_back(150 * std::cos(a), 150 * std::sin(a), models::kKappaTruth,
                            models::kAlphaTruth);
    }
  }
  static models::Vec3 At(double t) {
    const double a = t * 20.0 / 300.0;
    return models::Vec3(300 * std::cos(a), 300 * std::sin(a), 100);
  }
};

// Everything this process hears from the pipeline, stamped on arrival (steady clock).
class Observer {
 public:
  Observer(dds::Participant& p, int emitters)
      : rssi_(std::make_unique<dds::Reader<msg::RssiMeasurement>>(p)),
        estimates_(p),
        per_emitter_(static_cast<size_t>(emitters)) {
    rssi_->SetListener([this](dds::Reader<msg::RssiMeasurement>& r) {
      msg::RssiMeasurement m;
      const int64_t now = SteadyNowNs();
      while (r.Take(m)) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (first_rssi_ns_ == 0) first_rssi_ns_ = now;
        if (m.sample().seq() > max_seq_) {
          max_seq_ = m.sample().seq();
          max_seq_ns_ = now;
        }
      }
    });
    estimates_.SetListener([this](dds::Reader<msg::TargetEstimate>& r) { OnEstimates(r); });
  }
  ~Observer() {
    estimates_.SetListener(nullptr);
    StopRssi();
  }
  /// Stops listening to RssiMeasurement (it costs ingest a delivery per line).
  void StopRssi() {
    if (rssi_) rssi_->SetListener(nullptr);
    rssi_.reset();
  }

  // Lines of emitter index e that the next estimates must include to account for.
  void Expect(size_t e, uint64_t count, int64_t written_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    per_emitter_[e].pending.push_back({count, written_ns});
  }
  void StartLatency() {
    std::lock_guard<std::mutex> lock(mutex_);
    latency_on_ = true;
  }
  std::vector<double> latencies_us() {
    std::lock_guard<std::mutex> lock(mutex_);
    return latencies_us_;
  }
  uint64_t ukf_count(size_t e) {
    std::lock_guard<std::mutex> lock(mutex_);
    return per_emitter_[e].ukf;
  }
  uint64_t batch_count(size_t e) {
    std::lock_guard<std::mutex> lock(mutex_);
    return per_emitter_[e].batch;
  }
  /// Arrival of the estimate that last raised the UKF count of emitter index e.
  int64_t ukf_last_ns(size_t e) {
    std::lock_guard<std::mutex> lock(mutex_);
    return per_emitter_[e].ukf_ns;
  }
  void RssiMarks(uint64_t* max_seq, int64_t* max_seq_ns, int64_t* first_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    *max_seq = max_seq_;
    *max_seq_ns = max_seq_ns_;
    *first_ns = first_rssi_ns_;
  }
  void ResetFirstRssi() {
    std::lock_guard<std::mutex> lock(mutex_);
    first_rssi_ns_ = 0;
  }

 private:
  struct Pending {
    uint64_t count;
    int64_t written_ns;
  };
  struct PerEmitter {
    uint64_t ukf = 0, batch = 0;
    int64_t ukf_ns = 0, batch_ns = 0;  // arrival of the estimate that first reached the count
    std::deque<Pending> pending;
  };

  // On the middleware's thread: stamps each estimate as it arrives (no hop to another thread).
  void OnEstimates(dds::Reader<msg::TargetEstimate>& r) {
    msg::TargetEstimate e;
    while (r.Take(e)) {
      const int64_t now = SteadyNowNs();
      const size_t i = e.emitter_id() - 1;
      std::lock_guard<std::mutex> lock(mutex_);
      if (i >= per_emitter_.size()) continue;
      auto& pe = per_emitter_[i];
      if (e.estimator() == msg::ESTIMATOR_UKF) {
        if (e.measurements() > pe.ukf) {
          pe.ukf = e.measurements();
          pe.ukf_ns = now;
        }
        while (!pe.pending.empty() && pe.pending.front().count <= pe.ukf) {
          if (latency_on_) latencies_us_.push_back((now - pe.pending.front().written_ns) * 1e-3);
          pe.pending.pop_front();
        }
      } else if (e.estimator() == msg::ESTIMATOR_BATCH && e.measurements() > pe.batch) {
        pe.batch = e.measurements();
        pe.batch_ns = now;
      }
    }
  }

  std::unique_ptr<dds::Reader<msg::RssiMeasurement>> rssi_;
  dds::Reader<msg::TargetEstimate> estimates_;
  std::mutex mutex_;
  std::vector<PerEmitter> per_emitter_;
  std::vector<double> latencies_us_;
  bool latency_on_ = false;
  uint64_t max_seq_ = 0;
  int64_t max_seq_ns_ = 0, first_rssi_ns_ = 0;
};

// Publishes VehicleState along Sky::At at 50 Hz.
class Autopilot {
 public:
  explicit Autopilot(dds::Participant& p) : writer_(p, dds::EndpointOptions::AsNode(kVehicle)) {
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        const double t = SteadyNowNs() * 1e-9;
        const models::Vec3 s = Sky::At(t);
        msg::VehicleState v;
        v.vehicle_id(kVehicle);
        v.node_id(kVehicle);
        v.stamp_ns(WallNowNs());
        v.x_m(s.x());
        v.y_m(s.y());
        v.z_m(s.z());
        v.psi_rad(std::atan2(s.y(), s.x()) + M_PI / 2);
        v.speed_mps(20);
        v.turn_rate_rps(20.0 / 300.0);
        v.mode(msg::MODE_OFFBOARD);
        writer_.Write(v);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  ~Autopilot() {
    stop_.store(true);
    thread_.join();
  }

 private:
  dds::Writer<msg::VehicleState> writer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class LineMaker {
 public:
  LineMaker(const Sky& sky) : sky_(sky), rng_(7), noise_(0.0, models::kSigmaDb) {}
  // The next line (emitter index k % n) for the aircraft's position now.
  size_t Next(std::string* line) {
    const size_t e = k_++ % sky_.emitters.size();
    const double dbm = models::RssiPredict(sky_.emitters[e], Sky::At(SteadyNowNs() * 1e-9));
    *line = std::to_string(e + 1) + "," +
            std::to_string(models::DbmToReceiverByte(dbm + noise_(rng_))) + "\n";
    return e;
  }

 private:
  const Sky& sky_;
  size_t k_ = 0;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
};

}  // namespace meshsense::ping::detail
