#include "common/planning/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/models/bearing.h"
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

// Saturated pursuit: aim(t) is the point to steer at during step t.
template <typename Aim>
std::vector<double> Pursue(const Scenario& s, const VehicleState& v, Aim aim) {
  std::vector<double> u(s.steps);
  VehicleState cur = v;
  for (int t = 0; t < s.steps; ++t) {
    const Eigen::Vector2d a = aim(t);
    const double want = std::atan2(a[1] - cur.y_m, a[0] - cur.x_m);
    u[t] = std::clamp(models::WrapAngle(want - cur.psi_rad), -v.omega_max_rps, v.omega_max_rps);
    cur = Advance(cur, &u[t], 1, s.dt_s);
  }
  return u;
}

using Aims = std::vector<std::vector<Eigen::Vector2d>>;  // [aim][t]

// Targets first (the first `targets` aims), then the base, base-target midpoints, the other
// vehicles and base-vehicle midpoints.
Aims PursuitAims(const Scenario& s, const std::vector<std::vector<Vec3>>& others) {
  Aims aims;
  const Eigen::Vector2d base(s.base[0], s.base[1]);
  auto add = [&](auto point) {
    std::vector<Eigen::Vector2d> a(s.steps);
    for (int t = 0; t < s.steps; ++t) a[t] = point(t);
    aims.push_back(std::move(a));
  };
  auto target = [&](const TargetPrior& tg, int t) {
    const Vec4 m = PredictMean(s, tg, t + 1);
    return Eigen::Vector2d(m[0], m[1]);
  };
  for (const TargetPrior& tg : s.targets) add([&](int t) { return target(tg, t); });
  add([&](int) { return base; });
  for (const TargetPrior& tg : s.targets)
    add([&](int t) { return Eigen::Vector2d(0.5 * (target(tg, t) + base)); });
  for (const auto& path : others) {
    if (static_cast<int>(path.size()) < s.steps) continue;
    add([&](int t) { return Eigen::Vector2d(path[t][0], path[t][1]); });
    add([&](int t) {
      return Eigen::Vector2d(0.5 * (Eigen::Vector2d(path[t][0], path[t][1]) + base));
    });
  }
  return aims;
}

struct Scored {
  std::vector<double> u;
  double value;
};

// Pursuit-primitive search for vehicle n: pursue one aim; pursue a, then switch to b; or (among
// targets) a, b, c with two switches. Switch times on a grid of step g (coarsened until the
// candidates fit the budget). Returns the best `keep`, best first.
std::vector<Scored> PursuitSearch(const Scenario& s, int n, const Aims& aims, int targets,
                                  const Objective& f, int budget, int keep, int* used,
                                  std::chrono::steady_clock::time_point deadline) {
  const int A = static_cast<int>(aims.size()), T = s.steps;
  const VehicleState& v = s.vehicles[n];
  int g = std::max(1, static_cast<int>(std::lround(T / 12.0)));
  auto count = [&](int gg, bool triples) {
    const int sw = (T - 1) / gg;
    long c = A + static_cast<long>(A) * (A - 1) * sw;
    if (triples)
      c += static_cast<long>(targets) * (targets - 1) * (targets - 2) * sw * (sw - 1) / 2;
    return c;
  };
  bool triples = targets >= 3;
  while (count(g, triples) > budget && g < T) g *= 2;
  if (count(g, triples) > budget) triples = false;
  std::vector<Scored> all;
  const bool timed = deadline != std::chrono::steady_clock::time_point{};
  auto score = [&](int a, int b, int c, int t1, int t2) {
    if (static_cast<int>(all.size()) >= budget) return;
    if (timed && std::chrono::steady_clock::now() >= deadline) return;
    std::vector<double> u = Pursue(s, v, [&](int t) {
      const int which = t < t1 ? a : t < t2 ? b : c;
      return aims[which][t];
    });
    const double val = f(u.data());
    all.push_back({std::move(u), val});
  };
  for (int a = 0; a < A; ++a) score(a, a, a, T, T);
  for (int a = 0; a < A; ++a)
    for (int b = 0; b < A; ++b) {
      if (a == b) continue;
      for (int t1 = g; t1 < T; t1 += g) score(a, b, b, t1, T);
    }
  if (triples)
    for (int a = 0; a < targets; ++a)
      for (int b = 0; b < targets; ++b)
        for (int c = 0; c < targets; ++c) {
          if (a == b || b == c || a == c) continue;
          for (int t1 = g; t1 < T; t1 += g)
            for (int t2 = t1 + g; t2 < T; t2 += g) score(a, b, c, t1, t2);
        }
  *used = static_cast<int>(all.size());
  const int k = std::min<int>(keep, all.size());
  std::partial_sort(all.begin(), all.begin() + k, all.end(),
                    [](const Scored& x, const Scored& y) { return x.value > y.value; });
  all.resize(k);
  return all;
}

}  // namespace

GaResult OptimiseSlot(const Scenario& s, UtilityEvaluator* ev, int slot, const GaOptions& ga,
                      const std::vector<double>* first, const std::vector<double>* prev,
                      int shift) {
  const int n = ev->vehicle(slot);
  const double bound = s.vehicles[n].omega_max_rps;
  std::vector<std::vector<double>> seeds;
  if (first) seeds.push_back(*first);
  for (auto& x : ThesisSeeds(s.steps, bound, prev, shift)) seeds.push_back(std::move(x));
  // Tie-break towards the targets when nothing is in earshot (see GaOptions::approach_weight).
  std::vector<Eigen::Vector2d> goals;
  double pull = ga.approach_weight;
  if (n < static_cast<int>(s.goals.size())) {
    goals = {s.goals[n]};  // this vehicle's role (planning/roles.h)
    if (n < static_cast<int>(s.goal_pull.size())) pull = s.goal_pull[n];
  } else if (s.listen_radius_m > 0 && ga.approach_weight > 0) {
    goals = ApproachGoals(s, ga.approach_min_sigma_m, s.steps);
  }
  if (pull <= 0) goals.clear();
  const Objective f = [&](const double* u) {
    const double j = ev->EvaluateCandidate(slot, u);
    if (goals.empty()) return j;
    const Vec3& end = ev->candidate_position(s.steps - 1);
    double d = std::numeric_limits<double>::infinity();
    for (const auto& g : goals) d = std::min(d, std::hypot(end[0] - g[0], end[1] - g[1]));
    return j - pull * d * 1e-3;
  };
  // Budgets: evaluations (primitives, GA, polish shares of max_evaluations) and, if set, time
  // (the same shares of max_seconds; with only a time budget the primitives try at most 500).
  using SteadyClock = std::chrono::steady_clock;
  const auto start = SteadyClock::now();
  const bool timed = ga.max_seconds > 0;
  const bool counted = ga.max_evaluations > 0;
  const double share = ga.primitive_fraction >= 0 ? std::clamp(ga.primitive_fraction, 0.0, 0.9)
                                                  : std::clamp(s.steps / 150.0, 0.1, 1.0 / 3.0);
  const double polish_share = std::clamp(ga.polish_fraction, 0.0, 0.9);
  auto elapsed = [&] { return std::chrono::duration<double>(SteadyClock::now() - start).count(); };
  int used = 0;
  if (ga.guidance_seeds) {
    std::vector<std::vector<Vec3>> others;
    for (int k = 0; k < ev->slots(); ++k) {
      if (k == slot) continue;
      const Vec3* p = &ev->position(k, 0);
      others.emplace_back(p, p + s.steps);
    }
    const Aims aims = PursuitAims(s, others);
    const int keep = std::max(1, ga.population / 2);
    const int budget = counted ? static_cast<int>(share * ga.max_evaluations) : 500;
    const auto deadline = timed ? start + std::chrono::duration_cast<SteadyClock::duration>(
                                              std::chrono::duration<double>(share * ga.max_seconds))
                                : SteadyClock::time_point{};
    for (auto& sc : PursuitSearch(s, n, aims, static_cast<int>(s.targets.size()), f, budget, keep,
                                  &used, deadline))
      seeds.push_back(std::move(sc.u));
  }
  const int polish = counted ? static_cast<int>(polish_share * ga.max_evaluations) : 0;
  GaOptions o = ga;
  if (counted) o.max_evaluations = std::max(o.population, ga.max_evaluations - used - polish);
  if (timed) o.max_seconds = std::max(1e-3, (ga.max_seconds - elapsed()) * (1 - polish_share));
  GaResult g = MaximiseGa(f, s.steps, bound, seeds, o);
  g.evaluations += used;
  const double polish_s = timed ? std::max(0.0, ga.max_seconds - elapsed()) : 0.0;
  if ((counted && polish > s.steps + 2) || (!counted && timed && polish_share > 0)) {
    if (!timed || polish_s > 0) {
      GaResult l = LocalAscent(f, s.steps, bound, g.u, counted ? polish : 0, timed ? polish_s : 0);
      g.evaluations += l.evaluations;
      if (l.value > g.value) {
        g.u = l.u;
        g.value = l.value;
      }
    }
  }
  g.seconds = elapsed();
  return g;
}

std::vector<Eigen::Vector2d> ApproachGoals(const Scenario& s, double min_sigma_m, int t) {
  std::vector<Eigen::Vector2d> goals;
  for (const bool unknown_only : {min_sigma_m > 0, false}) {
    for (const TargetPrior& tg : s.targets) {
      const double sigma = std::sqrt(std::max(0.0, 0.5 * (tg.cov(0, 0) + tg.cov(1, 1))));
      if (unknown_only && sigma <= min_sigma_m) continue;
      const Vec4 m = PredictMean(s, tg, t);
      goals.emplace_back(m[0], m[1]);
    }
    if (!goals.empty()) break;  // else everything is localised: all of them
  }
  return goals;
}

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
    const std::vector<double>* prev =
        previous && static_cast<int>(previous->size()) > n ? &(*previous)[n] : nullptr;
    GaResult g =
        OptimiseSlot(s, &ev, static_cast<int>(i), ForVehicle(ga, n, 0), nullptr, prev, shift);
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
                              const GaOptions& ga, std::vector<int> order, double min_gain) {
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
    const double j_round = j;
    for (int n : order) {
      const std::vector<double> current = r.plan[n];
      GaResult g = OptimiseSlot(s, &ev, n, ForVehicle(ga, n, 1 + round), &current, nullptr, 0);
      r.evaluations += g.evaluations;
      if (Improves(g.value, j)) {
        r.plan[n] = g.u;
        ev.SetPlan(n, g.u.data());
        j = ev.Evaluate();
      }
    }
    ++r.rounds;
    if (!(j > j_round + min_gain * std::max(1e-12, std::abs(j_round)))) break;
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

PlanResult PlanGreedyOrder(const Scenario& s, const GaOptions& ga, const Plan* previous,
                           int shift) {
  const int nv = static_cast<int>(s.vehicles.size());
  PlanResult r;
  r.plan = StraightPlan(s);
  std::vector<int> remaining;
  for (int n = 0; n < nv; ++n) remaining.push_back(n);
  // Ties (e.g. nobody can deliver yet) go to the vehicle nearest the base.
  const std::vector<int> by_distance = AutoOrder(s);
  std::vector<int> rank(nv);
  for (int i = 0; i < nv; ++i) rank[by_distance[i]] = i;
  UtilityEvaluator ev;
  while (!remaining.empty()) {
    int best_n = -1;
    double best_v = -std::numeric_limits<double>::infinity();
    std::vector<double> best_u;
    for (int n : remaining) {
      std::vector<int> listed = r.order;
      listed.push_back(n);
      if (!ev.Init(s, listed).empty()) return r;
      for (size_t k = 0; k < r.order.size(); ++k)
        ev.SetPlan(static_cast<int>(k), r.plan[r.order[k]].data());
      const std::vector<double>* prev =
          previous && static_cast<int>(previous->size()) > n ? &(*previous)[n] : nullptr;
      GaResult g = OptimiseSlot(s, &ev, static_cast<int>(r.order.size()),
                                ForVehicle(ga, n, 100 + r.order.size()), nullptr, prev, shift);
      r.evaluations += g.evaluations;
      const bool better = g.value > best_v + 1e-12 * std::max(1.0, std::abs(best_v)) ||
                          (!(g.value < best_v - 1e-12 * std::max(1.0, std::abs(best_v))) &&
                           best_n >= 0 && rank[n] < rank[best_n]);
      if (best_n < 0 || better) {
        best_n = n;
        best_v = g.value;
        best_u = g.u;
      }
    }
    r.plan[best_n] = best_u;
    r.order.push_back(best_n);
    remaining.erase(std::find(remaining.begin(), remaining.end(), best_n));
  }
  r.utility = EvaluatePlan(s, r.plan);
  return r;
}

PlanResult PlanEpoch(const Scenario& s, const PlannerOptions& o, const Plan* previous, int shift) {
  if (o.ordering != Ordering::kAuto)
    return PlanHierarchical(s, OrderFor(s, o.ordering), o.ga, previous, shift);
  const int n = static_cast<int>(s.vehicles.size());
  const bool refine = o.refine_rounds > 0 && n > 1;
  auto finish = [&](PlanResult r, const GaOptions& ga) {
    if (!refine) return r;
    const std::vector<int> order = r.order;
    const int before = r.evaluations;
    r = RefineBestResponse(s, r, o.refine_rounds, ga, order);
    r.order = order;
    (void)before;
    return r;
  };
  if (o.greedy_order) return finish(PlanGreedyOrder(s, o.ga, previous, shift), o.ga);
  // Nearest-first, then (orders_tried > 1) its rotations so that each vehicle leads once; every
  // pass is refined and the best result kept.
  const std::vector<int> base = AutoOrder(s);
  const int tries = std::clamp(o.orders_tried <= 0 ? n : o.orders_tried, 1, std::max(1, n));
  PlanResult best;
  int evaluations = 0;
  for (int k = 0; k < tries; ++k) {
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = base[(i + k) % n];
    GaOptions ga = o.ga;
    if (k > 0) ga.seed = Rng::Derive(o.ga.seed, 500 + k);
    PlanResult r = finish(PlanHierarchical(s, order, ga, previous, shift), ga);
    evaluations += r.evaluations;
    if (k == 0 || r.utility > best.utility) best = r;
  }
  best.evaluations = evaluations;
  return best;
}

}  // namespace meshsense::planning
