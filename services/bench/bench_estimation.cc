// Benchmarks of the estimation core (issue 3): one measurement update of each sequential filter on
// a realistic flight, and the Ceres batch smoother over 1,000 and 10,000 measurements.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "common/estimation/batch.h"
#include "common/estimation/ekf.h"
#include "common/estimation/gaussian_sum.h"
#include "common/estimation/pf.h"
#include "common/estimation/simulate.h"
#include "common/estimation/ukf.h"

namespace meshsense {
namespace {

using estimation::RssiMeasurement;
using estimation::Status;

const std::vector<RssiMeasurement>& Flight() {
  static const std::vector<RssiMeasurement> ms = estimation::BenchmarkMeasurements(1500, 7);
  return ms;
}

// A filter started 100 m off in x and y, then updated with the flight's measurements in turn
// (wrapping around). Counts failed updates, which would return early.
template <typename Filter>
void RunUpdates(benchmark::State& state, Filter& f) {
  const auto& ms = Flight();
  size_t k = 0;
  int64_t failed = 0;
  for (auto _ : state) {
    const RssiMeasurement& m = ms[k];
    if (f.Update(m.rssi_dbm, m.sensor) != Status::kOk) ++failed;
    benchmark::DoNotOptimize(f.mean());
    if (++k == ms.size()) k = 0;
  }
  state.counters["failed"] = static_cast<double>(failed);
}

estimation::Vec4 Start() {
  estimation::Vec4 x = estimation::BenchmarkEmitter();
  x[0] += 100;
  x[1] += 100;
  return x;
}

void BM_EkfUpdate(benchmark::State& state) {
  estimation::RssiEkf f;
  f.Reset(Start(), estimation::RssiTuning::Thesis().p0);
  RunUpdates(state, f);
}
BENCHMARK(BM_EkfUpdate);

void BM_UkfUpdate(benchmark::State& state) {
  estimation::RssiUkf f(estimation::RssiTuning::Default(), estimation::UkfParams::Default());
  f.Reset(Start(), estimation::RssiTuning::Default().p0);
  RunUpdates(state, f);
}
BENCHMARK(BM_UkfUpdate);

// The default Gaussian-sum UKF after it has converged on a flight (usually one component left).
void BM_GaussianSumUkfUpdate(benchmark::State& state) {
  estimation::RssiGaussianSumUkf f(estimation::RssiTuning::Default());
  const auto& ms = Flight();
  f.InitializeDisc(ms.front().sensor, Start().tail<2>(),
                   estimation::RssiTuning::Thesis().p0.bottomRightCorner<2, 2>());
  for (const auto& m : ms) f.Update(m);
  state.counters["components"] = f.components();
  RunUpdates(state, f);
}
BENCHMARK(BM_GaussianSumUkfUpdate);

// The same filter right after InitializeDisc: every component updated (the worst case).
void BM_GaussianSumUkfFirstUpdate(benchmark::State& state) {
  estimation::RssiGaussianSumUkf f(estimation::RssiTuning::Default());
  const auto& ms = Flight();
  const Eigen::Vector2d radio = Start().tail<2>();
  const auto cov = estimation::RssiTuning::Thesis().p0.bottomRightCorner<2, 2>().eval();
  for (auto _ : state) {
    state.PauseTiming();
    f.InitializeDisc(ms.front().sensor, radio, cov);
    state.ResumeTiming();
    f.Update(ms.front());
  }
  f.InitializeDisc(ms.front().sensor, radio, cov);
  state.counters["components"] = f.components();
}
BENCHMARK(BM_GaussianSumUkfFirstUpdate);

void BM_PfUpdate(benchmark::State& state) {
  estimation::PfOptions o;
  o.particles = static_cast<int>(state.range(0));
  estimation::RssiParticleFilter f(estimation::RssiTuning::Thesis(), o);
  f.InitializeDisc(Flight().front().sensor, Start().tail<2>(),
                   estimation::RssiTuning::Thesis().p0.bottomRightCorner<2, 2>());
  RunUpdates(state, f);
  state.counters["resamples"] = static_cast<double>(f.resamples());
}
BENCHMARK(BM_PfUpdate)->Arg(2000);

void BM_PfPredict(benchmark::State& state) {
  estimation::PfOptions o;
  o.particles = static_cast<int>(state.range(0));
  estimation::RssiParticleFilter f(estimation::RssiTuning::Thesis(), o);
  f.InitializeDisc(Flight().front().sensor, Start().tail<2>(),
                   estimation::RssiTuning::Thesis().p0.bottomRightCorner<2, 2>());
  for (auto _ : state) benchmark::DoNotOptimize(f.Predict(0.2));
}
BENCHMARK(BM_PfPredict)->Arg(2000);

// Solve() over n measurements from a start 100 m off in x and y (a local solve, as the fusion
// service re-solves with a warm start), covariance included. The data are BenchmarkMeasurements,
// the same that services/bench/batch_vs_scipy.py gives scipy.optimize.least_squares.
void BatchSmoother(benchmark::State& state, estimation::BatchShape shape, bool covariance) {
  const int n = static_cast<int>(state.range(0));
  estimation::BatchOptions o;
  o.shape = shape;
  o.global_search = false;
  o.compute_covariance = covariance;
  estimation::BatchSmoother b(o);
  for (const auto& m : estimation::BenchmarkMeasurements(n)) b.Add(m);
  b.SetPrior(Start());
  int iterations = 0;
  int64_t failed = 0;
  for (auto _ : state) {
    b.SetInitialGuess(Start());
    const estimation::BatchSummary s = b.Solve();
    if (s.status != Status::kOk) ++failed;
    iterations = s.iterations;
    benchmark::DoNotOptimize(s.mean);
  }
  state.counters["iterations"] = iterations;
  state.counters["failed"] = static_cast<double>(failed);
}

// The default: one block of 5 residuals (square-root-information form of all measurements).
void BM_BatchSmoother(benchmark::State& state) {
  BatchSmoother(state, estimation::BatchShape::kCompressed, true);
}
BENCHMARK(BM_BatchSmoother)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// One block of n residuals.
void BM_BatchSmootherDenseBlock(benchmark::State& state) {
  BatchSmoother(state, estimation::BatchShape::kDenseBlock, true);
}
BENCHMARK(BM_BatchSmootherDenseBlock)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// One SizedCostFunction<1, 4> residual block per measurement.
void BM_BatchSmootherPerMeasurement(benchmark::State& state) {
  BatchSmoother(state, estimation::BatchShape::kPerMeasurement, true);
}
BENCHMARK(BM_BatchSmootherPerMeasurement)->Arg(10000)->Unit(benchmark::kMillisecond);

// The first Solve() of an emitter: global search (grid + extra starts), from the prior mean.
void BM_BatchSmootherFirstSolve(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto ms = estimation::BenchmarkMeasurements(n);
  for (auto _ : state) {
    state.PauseTiming();
    auto b = std::make_unique<estimation::BatchSmoother>();
    for (const auto& m : ms) b->Add(m);
    b->SetPrior(Start());
    state.ResumeTiming();
    benchmark::DoNotOptimize(b->Solve().mean);
    state.PauseTiming();
    b.reset();
    state.ResumeTiming();
  }
}
BENCHMARK(BM_BatchSmootherFirstSolve)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace meshsense
