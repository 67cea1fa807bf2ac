#include "common/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/planning/rng.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

const char* OrderingName(Ordering o) {
  switch (o) {
    case Ordering::kGiven:
      return "given";
    case Ordering::kReverse:
      return "reverse";
    case Ordering::kAuto:
      return "auto";
  }
  return "?";
}

bool ParseOrdering(const std::string& name, Ordering* out) {
  if (name == "given") return *out = Ordering::kGiven, true;
  if (name == "reverse") return *out = Ordering::kReverse, true;
  if (name == "auto") return *out = Ordering::kAuto, true;
  return false;
}

namespace {

GaOptions ForVehicle(const GaOptions& ga, int vehicle, int pass) {
  GaOptions g = ga;
  g.seed = Rng::Derive(ga.seed, static_cast<uint64_t>(vehicle), static_cast<uint64_t>(pass));
  return g;
}

bool Improves(double v, double j) { return v > j + 1e-12 * std::max(1.0, std::abs(j)); }

}  // namespace

PlanResult PlanHierarchical(const Scenario& s, const std::vector<int>& order, const GaOptions& ga,
                            const Plan* previous, int shift) {
  PlanResult r;
  r.order = order;
  r.plan = StraightPlan(s);
  UtilityEvaluator ev;
  for (size_t i = 0; i < order.size(); ++i) {
    const int n = order[i];
    std::vector<int> listed(order.begin(), order.begin() + i + 1);
    if (!ev.Init(s, listed).empty()) return r;
    for (size_t k = 0; k < i; ++k) ev.SetPlan(static_cast<int>(k), r.plan[order[k]].data());
    const double bound = s.vehicles[n].omega_max_rps;
    const std::vector<double>* prev =
        previous && static_cast<int>(previous->size()) > n ? &(*previous)[n] : nullptr;
    const auto seeds = ThesisSeeds(s.steps, bound, prev, shift);
    const int slot = static_cast<int>(i);
    GaResult g = MaximiseGa([&](const double* u) { return ev.EvaluateCandidate(slot, u); }, s.steps,
                            bound, seeds, ForVehicle(ga, n, 0));
    r.plan[n] = g.u;
    r.evaluations += g.evaluations;
  }
  r.utility = EvaluatePlan(s, r.plan);
  return r;
}

PlanResult PlanHierarchicalDiscrete(const Scenario& s, const std::vector<int>& order,
                                    const std::vector<std::vector<double>>& normalised) {
  PlanResult r;
  r.order = order;
  r.plan = StraightPlan(s);
  UtilityEvaluator ev;
  std::vector<double> u(s.steps);
  for (size_t i = 0; i < order.size(); ++i) {
    const int n = order[i];
    std::vector<int> listed(order.begin(), order.begin() + i + 1);
    if (!ev.Init(s, listed).empty()) return r;
    for (size_t k = 0; k < i; ++k) ev.SetPlan(static_cast<int>(k), r.plan[order[k]].data());
    double best = -1;
    for (const auto& c : normalised) {
      for (int t = 0; t < s.steps; ++t) u[t] = c[t] * s.vehicles[n].omega_max_rps;
      const double v = ev.EvaluateCandidate(static_cast<int>(i), u.data());
      ++r.evaluations;
      if (v > best) {
        best = v;
        r.plan[n] = u;
      }
    }
  }
  r.utility = EvaluatePlan(s, r.plan);
  return r;
}

PlanResult RefineBestResponse(const Scenario& s, const PlanResult& start, int rounds,
                              const GaOptions& ga, std::vector<int> order) {
  PlanResult r = start;
  if (order.empty()) {
    order.resize(s.vehicles.size());
    std::iota(order.begin(), order.end(), 0);
  }
  UtilityEvaluator ev;
  if (!ev.Init(s).empty()) return r;
  ev.SetPlans(r.plan);
  double j = ev.Evaluate();
  r.utility = j;
  for (int round = 0; round < rounds; ++round) {
    bool improved = false;
    for (int n : order) {
      const double bound = s.vehicles[n].omega_max_rps;
      auto seeds = ThesisSeeds(s.steps, bound, nullptr, 0);
      seeds.insert(seeds.begin(), r.plan[n]);
      GaResult g = MaximiseGa([&](const double* u) { return ev.EvaluateCandidate(n, u); }, s.steps,
                              bound, seeds, ForVehicle(ga, n, 1 + round));
      r.evaluations += g.evaluations;
      if (Improves(g.value, j)) {
        r.plan[n] = g.u;
        ev.SetPlan(n, g.u.data());
        j = ev.Evaluate();
        improved = true;
      }
    }
    ++r.rounds;
    if (!improved) break;
  }
  r.utility = j;
  return r;
}

std::vector<int> AutoOrder(const Scenario& s) {
  std::vector<int> order(s.vehicles.size());
  std::iota(order.begin(), order.end(), 0);
  auto dist = [&](int n) {
    const auto& v = s.vehicles[n];
    return (Vec3(v.x_m, v.y_m, v.z_m) - s.base).norm();
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist(a) < dist(b); });
  return order;
}

std::vector<int> OrderFor(const Scenario& s, Ordering o) {
  std::vector<int> order(s.vehicles.size());
  std::iota(order.begin(), order.end(), 0);
  if (o == Ordering::kReverse) std::reverse(order.begin(), order.end());
  if (o == Ordering::kAuto) order = AutoOrder(s);
  return order;
}

PlanResult PlanEpoch(const Scenario& s, const PlannerOptions& o, const Plan* previous, int shift) {
  PlanResult r = PlanHierarchical(s, OrderFor(s, o.ordering), o.ga, previous, shift);
  if (o.ordering == Ordering::kAuto && o.refine_rounds > 0) {
    std::vector<int> order = r.order;
    r = RefineBestResponse(s, r, o.refine_rounds, o.ga, order);
    r.order = order;
  }
  return r;
}

PlanResult PlanCentralised(const Scenario& s, const std::vector<Plan>& starts,
                           const CentralOptions& o) {
  const int nv = static_cast<int>(s.vehicles.size()), T = s.steps;
  PlanResult best;
  best.plan = StraightPlan(s);
  best.utility = EvaluatePlan(s, best.plan);
  int evaluations = 0;
  auto consider = [&](const PlanResult& r) {
    if (r.utility > best.utility) {
      best.plan = r.plan;
      best.utility = r.utility;
    }
  };
  // (1) the starts, best first.
  std::vector<PlanResult> ranked;
  for (const Plan& p : starts) {
    PlanResult r;
    r.plan = p;
    r.utility = EvaluatePlan(s, p);
    ranked.push_back(r);
    consider(r);
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const PlanResult& a, const PlanResult& b) { return a.utility > b.utility; });
  // (2) block-coordinate ascent from the best few.
  std::vector<Plan> refined;
  for (int i = 0; i < std::min<int>(o.refine_starts, ranked.size()); ++i) {
    GaOptions ga = o.ga;
    ga.seed = Rng::Derive(o.ga.seed, 1000 + i);
    PlanResult r = RefineBestResponse(s, ranked[i], o.max_rounds, ga);
    evaluations += r.evaluations;
    refined.push_back(r.plan);
    consider(r);
  }
  // (3) joint GA in normalised units x = u / omega_max.
  if (o.joint_evaluations > 0) {
    UtilityEvaluator ev;
    if (ev.Init(s).empty()) {
      std::vector<double> scale(nv);
      for (int n = 0; n < nv; ++n) scale[n] = std::max(1e-12, s.vehicles[n].omega_max_rps);
      auto encode = [&](const Plan& p) {
        std::vector<double> x(nv * T);
        for (int n = 0; n < nv; ++n)
          for (int t = 0; t < T; ++t) x[n * T + t] = p[n][t] / scale[n];
        return x;
      };
      std::vector<std::vector<double>> seeds;
      seeds.push_back(encode(best.plan));
      for (const Plan& p : refined) seeds.push_back(encode(p));
      for (const PlanResult& r : ranked) seeds.push_back(encode(r.plan));
      std::vector<double> u(T);
      auto objective = [&](const double* x) {
        for (int n = 0; n < nv; ++n) {
          for (int t = 0; t < T; ++t) u[t] = x[n * T + t] * scale[n];
          ev.SetPlan(n, u.data());
        }
        return ev.Evaluate();
      };
      GaOptions ga = o.ga;
      ga.population = o.joint_population;
      ga.max_evaluations = o.joint_evaluations;
      ga.sigma_start = 0.25;
      ga.mutation_prob = 0;
      ga.block = (T % std::max(1, o.ga.block) == 0) ? o.ga.block : 1;
      ga.seed = Rng::Derive(o.ga.seed, 2000);
      GaResult g = MaximiseGa(objective, nv * T, 1.0, seeds, ga);
      evaluations += g.evaluations;
      PlanResult r;
      r.plan = StraightPlan(s);
      for (int n = 0; n < nv; ++n)
        for (int t = 0; t < T; ++t) r.plan[n][t] = g.u[n * T + t] * scale[n];
      r.utility = EvaluatePlan(s, r.plan);
      // (4) polish.
      if (o.polish_rounds > 0) {
        GaOptions pg = o.ga;
        pg.seed = Rng::Derive(o.ga.seed, 3000);
        pg.sigma_start = 0.2;
        PlanResult p = RefineBestResponse(s, r, o.polish_rounds, pg);
        evaluations += p.evaluations;
        consider(p);
      }
      consider(r);
    }
  }
  best.evaluations = evaluations;
  return best;
}

}  // namespace meshsense::planning
