// Benchmarks of the models (route probabilities). Estimation and planning benchmarks live in
// bench_estimation.cc and bench_planning.cc.
#include <benchmark/benchmark.h>

#include <random>

#include "common/models/link.h"

namespace meshsense {
namespace {

void BM_RouteProbability(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-700, 700);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& x : p) x = Eigen::Vector3d(u(rng), u(rng), 100);
  p[0] = Eigen::Vector3d(0, 0, 2);
  const auto link = models::LinkModel::Thesis();
  models::RouteSolver::Result r;
  for (auto _ : state) {
    models::RouteSolver::Solve(p.data(), n, link, &r);
    benchmark::DoNotOptimize(r.beta[n - 1]);
  }
}
BENCHMARK(BM_RouteProbability)->Arg(5)->Arg(17);

}  // namespace
}  // namespace meshsense
