// meshsense-ping --pipeline: real processes, a writer on a pseudo-terminal -> meshsense-ingest ->
// meshsense-fusion -> TargetEstimate, measured from this process:
//  1. warm-up: lines at 100 Hz until the first estimate (discovery done, poses flowing);
//  2. throughput: `samples` lines written as fast as the pseudo-terminal takes them; ingest's rate
//     is lines / (arrival here of the last RssiMeasurement - first write), fusion's is
//     measurements / (arrival of the estimate that includes the last one - arrival of the first
//     RssiMeasurement);
//  3. latency: `samples` lines paced at --rate; a line's latency runs from its write to the
//     arrival of the first UKF estimate of its emitter whose measurement count includes it;
//  4. lost: measured lines that no estimate (UKF or, after backfill, batch) ever includes.
// Fusion runs with estimate_min_interval_s: 0.001 (per emitter), shorter than the gap between two
// lines of one emitter in the latency phase, so the latency is the pipeline's own, not a rate
// limiter's.

#include "pipeline.h"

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
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/io/serial.h"
#include "common/models/rssi.h"
#include "common/process/notify_listener.h"
#include "common/process/spawn.h"
#include "common/util/clock.h"
#include "common/util/units.h"

namespace meshsense::ping {

void AddPipelineFlags(CLI::App& app, PipelineOptions& o) {
  app.add_option("--rate", o.rate_hz,
                 "with --pipeline: lines per second of the latency phase (0: as fast as possible)");
  app.add_option("--emitters", o.emitters, "with --pipeline: emitters the lines cycle through")
      ->check(CLI::Range(1, 64));
  app.add_option("--keep", o.keep_dir, "with --pipeline: keep configs, journals and logs here");
  app.add_flag("--pipeline-udp", o.udp,
               "with --pipeline: DDS over UDP loopback and shared memory (default: shared memory "
               "only)");
}

namespace {

constexpr uint32_t kVehicle = 1;
// Fusion's per-emitter estimate rate limit here: with lines cycling over the emitters at the
// latency phase's rate, an emitter's next line comes later than this, so no line waits for it;
// in the throughput phase it keeps fusion from publishing an estimate per measurement.
constexpr double kEstimateIntervalS = 0.001;

std::string BinDir() {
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

}  // namespace

int RunPipeline(uint64_t samples, const PipelineOptions& o, bool json_out) {
  const int n_emitters = o.emitters;
  std::string dir = o.keep_dir;
  if (dir.empty()) {
    dir = (std::filesystem::temp_directory_path() / "meshsense-pipeline-XXXXXX").string();
    if (!mkdtemp(dir.data())) throw std::runtime_error("mkdtemp failed");
  } else {
    std::filesystem::create_directories(dir);
  }
  const uint32_t domain = 1 + static_cast<uint32_t>(getpid()) % 200;
  io::PseudoTerminal pty(115200);
  // One host: shared memory only (dds.udp false), as services of one node would be deployed.
  const std::string common = "health_period_s: 0.5\ndds:\n  domain_id: " + std::to_string(domain) +
                             "\n  udp: " + (o.udp ? "true" : "false") + "\n";
  {
    std::ofstream(dir + "/ingest.yaml")
        << "node_id: 1\n"
        << common << "ingest:\n  device: " << pty.slave_path()
        << "\n  baud: 115200\n  journal: " << dir << "/ingest-1.journal\n";
    std::ofstream(dir + "/fusion.yaml")
        << "node_id: 0\n"
        << common << "fusion:\n  journal: " << dir
        << "/fusion.journal\n  estimate_min_interval_s: " << kEstimateIntervalS
        << "\n"
           "  backfill_period_s: 0.1\n";
  }
  std::fprintf(stderr, "ping: pipeline in %s (DDS domain %u)\n", dir.c_str(), domain);
  const std::string bin = BinDir();
  Child fusion(bin + "/meshsense-fusion", dir + "/fusion.yaml", dir, "fusion");
  Child ingest(bin + "/meshsense-ingest", dir + "/ingest.yaml", dir, "ingest");
  if (!fusion.WaitReady(30)) throw std::runtime_error("fusion did not start:\n" + fusion.Tail());
  if (!ingest.WaitReady(30)) throw std::runtime_error("ingest did not start:\n" + ingest.Tail());

  dds::DdsOptions dopt;
  dopt.domain_id = domain;
  dopt.name = "meshsense-ping-pipeline";
  dopt.udp = o.udp;
  dds::Participant participant(dopt);
  Observer obs(participant, n_emitters);
  Autopilot autopilot(participant);
  Sky sky(n_emitters);
  LineMaker maker(sky);
  std::vector<uint64_t> lines(static_cast<size_t>(n_emitters), 0);  // lines per emitter
  std::string line;

  // 1. Warm-up.
  std::fprintf(stderr, "ping: warm-up (discovery, poses)\n");
  const int64_t warm_deadline = SteadyNowNs() + 30'000'000'000LL;
  auto all_estimated = [&] {
    for (size_t e = 0; e < lines.size(); ++e)
      if (obs.ukf_count(e) == 0) return false;
    return true;
  };
  while (!all_estimated()) {
    if (SteadyNowNs() > warm_deadline)
      throw std::runtime_error("no estimate within 30 s of warm-up\ningest: " + ingest.Tail() +
                               "\nfusion: " + fusion.Tail());
    ++lines[maker.Next(&line)];
    pty.Write(line);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Settle: the warm-up lines that had a pose are all fused; the rest never will be.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<uint64_t> base(lines.size());
  for (size_t e = 0; e < lines.size(); ++e) base[e] = obs.ukf_count(e);
  uint64_t base_seq = 0;
  int64_t ignore_ns = 0, ignore2 = 0;
  obs.RssiMarks(&base_seq, &ignore_ns, &ignore2);
  std::vector<uint64_t> expect = base;  // UKF count that includes the next line of each emitter

  // 2. Throughput.
  std::fprintf(stderr, "ping: throughput, %llu lines as fast as possible\n",
               static_cast<unsigned long long>(samples));
  std::string blast;
  blast.reserve(samples * 8);
  for (uint64_t i = 0; i < samples; ++i) {
    const size_t e = maker.Next(&line);
    ++expect[e];
    blast += line;
  }
  obs.ResetFirstRssi();
  const double cpu0_ingest = ingest.CpuSeconds(), cpu0_fusion = fusion.CpuSeconds();
  const int64_t t_start = SteadyNowNs();
  for (size_t off = 0; off < blast.size(); off += 4096)
    pty.Write(blast.data() + off, std::min<size_t>(4096, blast.size() - off));
  const int64_t t_written = SteadyNowNs();
  // Done when ingest has published every line and fusion's live filters have settled: all lines
  // fused, or no UKF count moved for 300 ms (a live sample dropped on the way arrives later by
  // backfill; fusion's rate counts what it fused live, up to the last live update).
  const int64_t deadline = SteadyNowNs() + 60'000'000'000LL;
  uint64_t max_seq = 0;
  int64_t max_seq_ns = 0, first_rssi_ns = 0;
  uint64_t fused = 0, last_fused = 0;
  int64_t last_change_ns = SteadyNowNs();
  while (SteadyNowNs() < deadline) {
    obs.RssiMarks(&max_seq, &max_seq_ns, &first_rssi_ns);
    fused = 0;
    for (size_t e = 0; e < lines.size(); ++e) fused += obs.ukf_count(e) - base[e];
    if (fused != last_fused) {
      last_fused = fused;
      last_change_ns = SteadyNowNs();
    }
    if (max_seq >= base_seq + samples &&
        (fused >= samples || SteadyNowNs() - last_change_ns > 300'000'000))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double cpu1_ingest = ingest.CpuSeconds(), cpu1_fusion = fusion.CpuSeconds();
  int64_t t_fused = 0;
  for (size_t e = 0; e < lines.size(); ++e) t_fused = std::max(t_fused, obs.ukf_last_ns(e));
  const double ingest_s = (max_seq_ns - t_start) * 1e-9;
  const double fusion_s = (t_fused - first_rssi_ns) * 1e-9;
  const double ingest_rate = max_seq >= base_seq + samples && ingest_s > 0 ? samples / ingest_s : 0;
  const double fusion_rate = fusion_s > 0 ? fused / fusion_s : 0;
  const double e2e_rate = t_fused > t_start ? fused / ((t_fused - t_start) * 1e-9) : 0;

  // 3. Latency, paced.
  const double rate = o.rate_hz > 0 ? o.rate_hz : 1e9;
  std::fprintf(stderr, "ping: latency, %llu lines at %.0f Hz\n",
               static_cast<unsigned long long>(samples), o.rate_hz);
  obs.StopRssi();
  // Let the throughput phase drain completely first.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // Live samples the throughput phase lost (they arrive later by backfill, batch only) do not
  // count in the UKF: match latency lines against the UKF's own count from here on.
  std::vector<uint64_t> ukf_expect(lines.size());
  for (size_t e = 0; e < lines.size(); ++e) ukf_expect[e] = obs.ukf_count(e);
  obs.StartLatency();
  const int64_t period_ns = static_cast<int64_t>(1e9 / rate);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (uint64_t i = 0; i < samples; ++i) {
    const size_t e = maker.Next(&line);
    ++expect[e];
    ++ukf_expect[e];
    if (o.rate_hz > 0) {
      next.tv_nsec += period_ns;
      while (next.tv_nsec >= 1'000'000'000) {
        next.tv_nsec -= 1'000'000'000;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);  // no spinning
    }
    const int64_t w = SteadyNowNs();
    obs.Expect(e, ukf_expect[e], w);
    pty.Write(line);
  }

  // 4. Lost: every measured line must end up in an estimate (UKF live, or batch after backfill).
  const uint64_t measured = 2 * samples;
  auto included = [&] {
    uint64_t in = 0;
    for (size_t e = 0; e < lines.size(); ++e)
      in += std::min(expect[e], std::max(obs.ukf_count(e), obs.batch_count(e))) - base[e];
    return in;
  };
  const int64_t lost_deadline = SteadyNowNs() + 30'000'000'000LL;
  while (included() < measured && SteadyNowNs() < lost_deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const uint64_t in = included();
  uint64_t live = 0;
  for (size_t e = 0; e < lines.size(); ++e) live += std::min(expect[e], obs.ukf_count(e)) - base[e];
  const std::vector<double> lat = obs.latencies_us();
  const double cpu2_ingest = ingest.CpuSeconds(), cpu2_fusion = fusion.CpuSeconds();

  ingest.Stop();
  fusion.Stop();

  nlohmann::json out;
  out["samples"] = samples;
  out["emitters"] = n_emitters;
  out["ingest_lines_per_s"] = ingest_rate;
  out["fusion_measurements_per_s"] = fusion_rate;
  out["end_to_end_lines_per_s"] = e2e_rate;
  out["throughput_fused_live"] = fused;
  out["write_lines_per_s"] = samples / std::max(1e-9, (t_written - t_start) * 1e-9);
  out["latency"] = {{"p50_us", Percentile(lat, 0.50)},
                    {"p90_us", Percentile(lat, 0.90)},
                    {"p99_us", Percentile(lat, 0.99)},
                    {"max_us", lat.empty() ? 0.0 : *std::max_element(lat.begin(), lat.end())},
                    {"samples", lat.size()},
                    {"rate_hz", o.rate_hz}};
  out["lost"] = measured - in;
  out["arrived_by_backfill"] = in - live;
  out["fusion_estimate_min_interval_s"] = kEstimateIntervalS;
  out["dds_transport"] = o.udp ? "udp+shm" : "shm";
  // CPU the services spent per line in each phase (a loaded machine slows the rates above, not
  // these).
  out["cpu_us_per_line"] = {{"throughput",
                             {{"ingest", (cpu1_ingest - cpu0_ingest) / samples * 1e6},
                              {"fusion", (cpu1_fusion - cpu0_fusion) / samples * 1e6}}},
                            {"latency",
                             {{"ingest", (cpu2_ingest - cpu1_ingest) / samples * 1e6},
                              {"fusion", (cpu2_fusion - cpu1_fusion) / samples * 1e6}}}};
  if (json_out) {
    std::cout << out.dump(2) << std::endl;
  } else {
    std::printf(
        "ingest %.0f lines/s, fusion %.0f measurements/s, line->estimate p50 %.0f us p99 "
        "%.0f us (%zu at %.0f Hz), lost %llu\n",
        ingest_rate, fusion_rate, Percentile(lat, 0.5), Percentile(lat, 0.99), lat.size(),
        o.rate_hz, static_cast<unsigned long long>(measured - in));
  }
  if (o.keep_dir.empty()) std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace meshsense::ping
