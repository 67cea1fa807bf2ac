#include "common/planning/ga.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/planning/rng.h"

namespace meshsense::planning {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

}  // namespace

std::vector<std::vector<double>> ThesisSeeds(int steps, double bound,
                                             const std::vector<double>* previous, int shift) {
  std::vector<std::vector<double>> seeds;
  if (previous && !previous->empty()) {
    std::vector<double> s(steps, 0.0);
    for (int t = 0; t + shift < static_cast<int>(previous->size()) && t < steps; ++t)
      s[t] = (*previous)[t + shift];
    seeds.push_back(s);
  }
  seeds.push_back(std::vector<double>(steps, 0.0));
  seeds.push_back(std::vector<double>(steps, -bound));
  seeds.push_back(std::vector<double>(steps, bound));
  return seeds;
}

GaResult MaximiseGa(const Objective& f, int steps, double bound,
                    const std::vector<std::vector<double>>& seeds, const GaOptions& o) {
  const auto start = Clock::now();
  const int block = std::max(1, o.block);
  const int genes = (steps + block - 1) / block;
  const int pop_size = std::max(2, o.population);
  const int elites = std::clamp(o.elites, 0, pop_size - 1);
  // max_evaluations <= 0: only the time budget binds (or 5000 evaluations if neither is set).
  const int budget = o.max_evaluations > 0 ? o.max_evaluations
                     : o.max_seconds > 0   ? std::numeric_limits<int>::max()
                                           : 5000;
  const double pm = o.mutation_prob > 0 ? o.mutation_prob : std::min(1.0, 1.5 / genes);
  Rng rng(o.seed);

  std::vector<double> u(steps);
  GaResult result;
  result.value = -std::numeric_limits<double>::infinity();
  result.u.assign(steps, 0.0);
  std::vector<double> best_genes(genes, 0.0);

  auto expand = [&](const double* g) {
    for (int t = 0; t < steps; ++t) u[t] = g[t / block];
  };
  auto evaluate = [&](const double* g) {
    expand(g);
    double v = f(u.data());
    if (!std::isfinite(v)) v = -std::numeric_limits<double>::infinity();
    ++result.evaluations;
    if (v > result.value) {
      result.value = v;
      std::copy(g, g + genes, best_genes.begin());
    }
    return v;
  };
  auto out_of_time = [&] {
    if (o.max_seconds > 0 && Seconds(start) >= o.max_seconds) {
      result.time_budget_hit = true;
      return true;
    }
    return false;
  };

  std::vector<double> pop, fit;
  pop.reserve(pop_size * genes);
  // Seeds, block-averaged and clamped, without exact duplicates.
  for (const auto& s : seeds) {
    if (static_cast<int>(fit.size()) >= pop_size) break;
    std::vector<double> g(genes, 0.0);
    for (int i = 0; i < genes; ++i) {
      double sum = 0;
      int cnt = 0;
      for (int t = i * block; t < std::min(steps, (i + 1) * block); ++t) {
        sum += t < static_cast<int>(s.size()) ? s[t] : 0.0;
        ++cnt;
      }
      g[i] = std::clamp(cnt ? sum / cnt : 0.0, -bound, bound);
    }
    bool dup = false;
    for (size_t k = 0; k < fit.size() && !dup; ++k)
      dup = std::equal(g.begin(), g.end(), pop.begin() + k * genes);
    if (dup) continue;
    pop.insert(pop.end(), g.begin(), g.end());
    fit.push_back(0.0);
  }
  while (static_cast<int>(fit.size()) < pop_size) {
    for (int i = 0; i < genes; ++i) pop.push_back(rng.Uniform(-bound, bound));
    fit.push_back(0.0);
  }
  int evaluated = 0;
  for (int k = 0; k < pop_size && result.evaluations < budget; ++k, ++evaluated)
    fit[k] = evaluate(&pop[k * genes]);
  if (evaluated < pop_size) {
    pop.resize(evaluated * genes);
    fit.resize(evaluated);
  }

  std::vector<double> next(pop_size * genes), next_fit(pop_size);
  std::vector<int> order(fit.size());
  const int n_now = static_cast<int>(fit.size());
  auto tournament = [&](int n) {
    int best = rng.Index(n);
    for (int k = 1; k < std::max(1, o.tournament); ++k) {
      const int c = rng.Index(n);
      if (fit[c] > fit[best]) best = c;
    }
    return best;
  };

  while (result.evaluations < budget && n_now == pop_size && !out_of_time()) {
    const double progress = o.max_seconds > 0 && o.max_evaluations <= 0
                                ? std::min(1.0, Seconds(start) / o.max_seconds)
                                : static_cast<double>(result.evaluations) / budget;
    const double sigma =
        bound * o.sigma_start * std::pow(o.sigma_end / o.sigma_start, std::min(1.0, progress));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fit[a] > fit[b]; });
    int filled = 0;
    for (; filled < elites; ++filled) {
      std::copy_n(&pop[order[filled] * genes], genes, &next[filled * genes]);
      next_fit[filled] = fit[order[filled]];
    }
    for (; filled < pop_size && result.evaluations < budget; ++filled) {
      double* c = &next[filled * genes];
      const double* a = &pop[tournament(pop_size) * genes];
      const double* b = &pop[tournament(pop_size) * genes];
      std::copy_n(a, genes, c);
      if (rng.Uniform() < o.crossover_prob) {
        const double r = rng.Uniform();
        if (r < 0.4) {  // two-point: a contiguous stretch of the trajectory from b
          int i = rng.Index(genes), j = rng.Index(genes);
          if (i > j) std::swap(i, j);
          for (int k = i; k <= j; ++k) c[k] = b[k];
        } else if (r < 0.7) {  // uniform
          for (int k = 0; k < genes; ++k)
            if (rng.Uniform() < 0.5) c[k] = b[k];
        } else {  // blend (arithmetic, slightly extrapolating)
          const double lam = rng.Uniform(-0.25, 1.25);
          for (int k = 0; k < genes; ++k) c[k] = a[k] + lam * (b[k] - a[k]);
        }
      }
      bool mutated = false;
      for (int k = 0; k < genes; ++k)
        if (rng.Uniform() < pm) {
          c[k] += sigma * rng.Normal();
          mutated = true;
        }
      if (!mutated) c[rng.Index(genes)] += sigma * rng.Normal();
      if (rng.Uniform() < o.segment_prob) {
        int i = rng.Index(genes), j = rng.Index(genes);
        if (i > j) std::swap(i, j);
        const double r = rng.Uniform();
        const double v = r < 0.3    ? -bound
                         : r < 0.6  ? bound
                         : r < 0.75 ? 0.0
                                    : rng.Uniform(-bound, bound);
        for (int k = i; k <= j; ++k) c[k] = v;
      }
      for (int k = 0; k < genes; ++k) c[k] = std::clamp(c[k], -bound, bound);
      next_fit[filled] = evaluate(c);
    }
    if (filled < pop_size) break;  // budget spent mid-generation
    pop.swap(next);
    fit.swap(next_fit);
    ++result.generations;
  }
  expand(best_genes.data());
  result.u = u;
  result.seconds = Seconds(start);
  return result;
}

GaResult LocalAscent(const Objective& f, int dim, double bound, const std::vector<double>& x0,
                     int max_evaluations, double max_seconds) {
  const auto start = Clock::now();
  if (max_evaluations <= 0) max_evaluations = std::numeric_limits<int>::max();
  auto late = [&] { return max_seconds > 0 && Seconds(start) >= max_seconds; };
  GaResult r;
  std::vector<double> x(dim), g(dim), xn(dim), gn(dim), xt(dim);
  for (int i = 0; i < dim; ++i)
    x[i] = std::clamp(i < static_cast<int>(x0.size()) ? x0[i] : 0.0, -bound, bound);
  auto eval = [&](const std::vector<double>& v) {
    ++r.evaluations;
    const double y = f(v.data());
    return std::isfinite(y) ? y : -std::numeric_limits<double>::infinity();
  };
  double fx = eval(x);
  const double h = 1e-6 * std::max(bound, 1e-9);
  auto gradient = [&](const std::vector<double>& at, double f_at, std::vector<double>* out) {
    xt = at;
    for (int i = 0; i < dim; ++i) {
      // Step inwards at the upper bound so the probe stays feasible.
      const double step = at[i] + h > bound ? -h : h;
      xt[i] = at[i] + step;
      (*out)[i] = (eval(xt) - f_at) / step;
      xt[i] = at[i];
    }
  };
  auto project = [&](const std::vector<double>& from, const std::vector<double>& dir, double a,
                     std::vector<double>* out) {
    for (int i = 0; i < dim; ++i) (*out)[i] = std::clamp(from[i] + a * dir[i], -bound, bound);
  };
  if (dim > 0 && max_evaluations > dim + 2) {
    gradient(x, fx, &g);
    double gnorm = 0;
    for (double v : g) gnorm += v * v;
    double alpha = gnorm > 0 ? 0.1 * bound / std::sqrt(gnorm / dim) : 0.0;
    while (r.evaluations + dim + 2 <= max_evaluations && alpha > 0 && !late()) {
      double fn = -std::numeric_limits<double>::infinity();
      bool accepted = false;
      for (int tries = 0; tries < 8 && r.evaluations < max_evaluations; ++tries) {
        project(x, g, alpha, &xn);
        fn = eval(xn);
        if (fn > fx) {
          accepted = true;
          break;
        }
        alpha *= 0.25;
      }
      if (!accepted) break;
      if (r.evaluations + dim + 1 > max_evaluations) {
        x = xn;
        fx = fn;
        break;
      }
      gradient(xn, fn, &gn);
      // Barzilai-Borwein step for ascent: |s^T s / s^T y| with s = dx, y = dg.
      double ss = 0, sy = 0;
      for (int i = 0; i < dim; ++i) {
        const double sx = xn[i] - x[i], yg = gn[i] - g[i];
        ss += sx * sx;
        sy += sx * yg;
      }
      x.swap(xn);
      g.swap(gn);
      fx = fn;
      alpha = std::abs(sy) > 1e-300 ? std::min(ss / std::abs(sy), 1e3 * bound) : alpha * 2;
    }
  }
  r.u = x;
  r.value = fx;
  r.seconds = Seconds(start);
  return r;
}

}  // namespace meshsense::planning
