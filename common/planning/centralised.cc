// The centralised reference planner (docs/planning.md): every aircraft's plan searched jointly,
// from given starts, then refined by best response. Slow; what the hierarchical planners of
// planner.cc are measured against.
#include <algorithm>
#include <vector>

#include "common/planning/ga.h"
#include "common/planning/planner.h"
#include "common/planning/rng.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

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
