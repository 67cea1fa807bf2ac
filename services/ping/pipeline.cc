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

#include "pipeline_parts.h"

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

using detail::Autopilot;
using detail::BinDir;
using detail::Child;
using detail::kEstimateIntervalS;
using detail::kVehicle;
using detail::LineMaker;
using detail::Observer;
using detail::Sky;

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
