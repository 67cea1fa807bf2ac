// Benchmark of the fusion centre's live path (issue 14, scale): FusionCore taking measurements of
// 8 aircraft over N emitters (journal append, sequence bookkeeping, the live Gaussian-sum UKF of
// each emitter, batch bookkeeping), as fusion's loop thread runs it. Items per second against the
// rate 8 aircraft produce (docs/estimation.md, "Scale").
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "common/models/rssi.h"
#include "common/service/health.h"
#include "services/fusion/fusion_core.h"

namespace meshsense {
namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'800'000'000 * kS;
constexpr int kAircraft = 8;

void BM_FusionLive(benchmark::State& state) {
  const int emitters = static_cast<int>(state.range(0));
  std::string dir = (std::filesystem::temp_directory_path() / "meshsense-bench-XXXXXX").string();
  if (!mkdtemp(dir.data())) {
    state.SkipWithError("mkdtemp failed");
    return;
  }
  {
    Health health;
    fusion::FusionOptions o;
    o.journal.path = dir + "/fusion.journal";
    o.journal.sync_interval_s = 0.2;  // fusion's default
    fusion::FusionCore core(o, health);
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, models::kSigmaDb);
    std::vector<estimation::Vec4> truth;
    for (int j = 0; j < emitters; ++j)
      truth.emplace_back(-900.0 + 1800.0 * (j % 8) / 7.0, -900.0 + 1800.0 * (j / 8) / 7.0,
                         models::kKappaTruth, models::kAlphaTruth);
    std::vector<uint64_t> seq(kAircraft, 0);
    std::vector<msg::TargetEstimate> out;
    uint64_t k = 0;
    for (auto _ : state) {
      // Aircraft round-robin, each circling its own point at 18 m/s; 5 Hz per aircraft in time.
      const int a = static_cast<int>(k % kAircraft);
      const int e = static_cast<int>((k / kAircraft) % static_cast<uint64_t>(emitters));
      const double t = static_cast<double>(k / kAircraft) * 0.2;
      const double ang = 18.0 * t / 300.0 + a;
      const estimation::Vec3 s(truth[e][0] + 300 * std::cos(ang), truth[e][1] + 300 * std::sin(ang),
                               100);
      msg::RssiMeasurement m;
      m.vehicle_id(static_cast<uint32_t>(a + 1));
      m.node_id(static_cast<uint32_t>(a + 1));
      msg::RssiSample& x = m.sample();
      x.seq(++seq[a]);
      const int64_t stamp = kT0 + static_cast<int64_t>(t * 1e9);
      x.stamp_ns(stamp);
      x.emitter_id(static_cast<uint32_t>(e + 1));
      x.rssi_dbm(static_cast<float>(models::RssiPredict(truth[e], s) + noise(rng)));
      x.pose().x_m(s.x());
      x.pose().y_m(s.y());
      x.pose().z_m(s.z());
      x.pose().psi_rad(static_cast<float>(ang + M_PI / 2));
      x.flags(0x03);
      core.OnMeasurement(m, stamp, stamp - kT0 + kS);
      core.FlushIfAbove(32 * 1024);
      if (k % 256 == 0) {
        out.clear();
        core.DueEstimates(stamp - kT0 + kS, 0, &out);
      }
      ++k;
    }
    state.SetItemsProcessed(static_cast<int64_t>(k));
    state.counters["emitters"] = emitters;
    // The share fused by the live filter (the rest would be a benchmark that measures rejects).
    state.counters["fused_live_share"] =
        k > 0 ? static_cast<double>(health.Value("fused_live")) / static_cast<double>(k) : 0.0;
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_FusionLive)->Arg(10)->Arg(50);

}  // namespace
}  // namespace meshsense
