// Benchmarks of the planning core (issue 4): one utility evaluation of a candidate trajectory and
// one full hierarchical planning epoch at the default GA budget.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/planning/planner.h"
#include "common/planning/rng.h"
#include "common/planning/utility.h"

namespace meshsense {
namespace {

using planning::Comm;
using planning::Rng;
using planning::Scenario;

// Vehicles 200-700 m from the base with the thesis's airframes, RSSI emitters with the thesis's
// P0 within 900 m, 10 steps of 1 s; multi-hop routes when there is more than one vehicle.
Scenario BenchScenario(int vehicles, int targets, uint64_t seed) {
  Rng rng(seed);
  Scenario s;
  s.comm = vehicles > 1 ? Comm::kMultihop : Comm::kDirect;
  s.steps = 10;
  s.measurements_per_step = 5;
  for (int n = 0; n < vehicles; ++n) {
    planning::VehicleState v;
    const double r = rng.Uniform(200, 700), a = rng.Uniform(-M_PI, M_PI);
    v.x_m = r * std::cos(a);
    v.y_m = r * std::sin(a);
    v.z_m = n % 2 ? 120 : 100;
    v.psi_rad = rng.Uniform(-M_PI, M_PI);
    v.v0_mps = n % 2 ? 14 : 18;
    v.omega_max_rps = (n % 2 ? 23.2 : 18.0) * M_PI / 180;
    s.vehicles.push_back(v);
  }
  for (int j = 0; j < targets; ++j) {
    planning::TargetPrior t;
    t.mean = planning::Vec4(rng.Uniform(-900, 900), rng.Uniform(-900, 900), 11.5, 3.5);
    t.cov = planning::Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
    s.targets.push_back(t);
  }
  return s;
}

// One candidate trajectory of the last vehicle, the others fixed (the planner's inner loop).
void BM_UtilityEval(benchmark::State& state) {
  const int vehicles = static_cast<int>(state.range(0));
  const int targets = static_cast<int>(state.range(1));
  const Scenario s = BenchScenario(vehicles, targets, 1);
  planning::UtilityEvaluator ev;
  if (!ev.Init(s).empty()) {
    state.SkipWithError("bad scenario");
    return;
  }
  Rng rng(2);
  for (int k = 0; k + 1 < vehicles; ++k) {
    std::vector<double> u(s.steps);
    for (double& x : u) x = rng.Uniform(-0.3, 0.3);
    ev.SetPlan(k, u.data());
  }
  constexpr int kCandidates = 64;
  std::vector<std::vector<double>> cands(kCandidates, std::vector<double>(s.steps));
  const double w = s.vehicles.back().omega_max_rps;
  for (auto& c : cands)
    for (double& x : c) x = rng.Uniform(-w, w);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ev.EvaluateCandidate(vehicles - 1, cands[i].data()));
    i = (i + 1) % kCandidates;
  }
}
BENCHMARK(BM_UtilityEval)->Args({1, 1})->Args({1, 3})->Args({3, 3})->Args({4, 1});

// One planning epoch of `vehicles` vehicles over `targets` emitters, multi-hop, with options `o`.
void RunEpochs(benchmark::State& state, planning::PlannerOptions o, int vehicles, int targets) {
  const Scenario s = BenchScenario(vehicles, targets, 3);
  uint64_t seed = 1;
  int evaluations = 0;
  for (auto _ : state) {
    o.ga.seed = seed++;
    planning::PlanResult r = planning::PlanEpoch(s, o);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r.utility);
  }
  state.counters["evaluations"] = evaluations;
}

// A full hierarchical epoch at the default budget (GaOptions: 5000 evaluations per vehicle, 5x
// the thesis's 1000): one pass in the given order.
void BM_PlanEpoch(benchmark::State& state) {
  RunEpochs(state, planning::PlannerOptions{}, static_cast<int>(state.range(0)), 3);
}
BENCHMARK(BM_PlanEpoch)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond);

// Scale (docs/planning.md, "Scale"): BM_PlanEpoch/<vehicles>/<emitters> for 8 and 16 aircraft
// with 10 and 50 emitters, the same epoch.
void PlanEpochScaled(benchmark::State& state, int vehicles, int targets) {
  RunEpochs(state, planning::PlannerOptions{}, vehicles, targets);
}
const bool kScaledRegistered = [] {
  for (int v : {8, 16})
    for (int t : {10, 50})
      benchmark::RegisterBenchmark(
          ("BM_PlanEpoch/" + std::to_string(v) + "/" + std::to_string(t)).c_str(), PlanEpochScaled,
          v, t)
          ->Unit(benchmark::kMillisecond);
  return true;
}();

// The epoch the lab's closed loop and experiments plan with: the `auto` order (nearest to the base
// first) followed by best-response refinement rounds (PlannerOptions::refine_rounds).
void BM_PlanEpochAuto(benchmark::State& state) {
  planning::PlannerOptions o;
  o.ordering = planning::Ordering::kAuto;
  RunEpochs(state, o, static_cast<int>(state.range(0)), 3);
}
BENCHMARK(BM_PlanEpochAuto)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace meshsense
