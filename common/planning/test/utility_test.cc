#include "common/planning/utility.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/planning/rng.h"
#include "common/planning/test/test_scenarios.h"

namespace meshsense::planning {
namespace {

TEST(Utility, HandComputationOneVehicleOneStep) {
  // One aircraft at (0, 0, 100) heading North at 18 m/s flies straight for one 1 s step to
  // s_1 = (18, 0, 100); one emitter believed at (200, 0) with kappa 11.5, alpha 3.5.
  Scenario s;
  s.comm = Comm::kDirect;
  s.steps = 1;
  s.vehicles = {VehicleState{0, 0, 100, 0, 18, 0.3}};
  TargetPrior e;
  e.mean = Vec4(200, 0, 11.5, 3.5);
  e.cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  s.targets = {e};
  // By hand: P_1^- = P_0 + Q (diagonal); H = [-10 a dx / (r^2 ln 10), 0, 1, -10 log10 r];
  // J = 1/2 log(1 + beta H P^- H^T / R), beta = beta(|s_1 - base|).
  const double dx = 200 - 18, dz = 100, r2 = dx * dx + dz * dz;
  const double h0 = -10 * 3.5 * dx / (r2 * std::log(10.0));
  const double h3 = -10 * std::log10(std::sqrt(r2));
  const double p0 = 2e4 + 1e-2, p2 = 1e-7 + 5e-10, p3 = 2e-4 + 5e-9;
  const double hph = h0 * h0 * p0 + 1.0 * p2 + h3 * h3 * p3;
  const double d_base = std::sqrt(18.0 * 18.0 + 98.0 * 98.0);
  const double beta = 0.5 * std::erfc((d_base - 461) / 195) - 0.085;
  const double expected = 0.5 * std::log(1 + beta * hph / (2.9 * 2.9));

  std::string err;
  UtilityDetails d;
  const double j = EvaluatePlan(s, {{0.0}}, &d, &err);
  ASSERT_TRUE(err.empty()) << err;
  EXPECT_NEAR(j, expected, 1e-12 * expected);
  EXPECT_NEAR(d.beta[0][0], beta, 1e-15);
  EXPECT_NEAR(ReferenceUtility(s, {{0.0}}), expected, 1e-9 * expected);
  // Perfect communication drops the beta.
  s.comm = Comm::kPerfect;
  EXPECT_NEAR(EvaluatePlan(s, {{0.0}}), 0.5 * std::log(1 + hph / (2.9 * 2.9)), 1e-12);
}

TEST(Utility, BearingHandComputationOneStep) {
  // Target at (0, 300) moving North at 2 m/s; aircraft at the origin heading North: s_1 = (18, 0).
  Scenario s;
  s.comm = Comm::kPerfect;
  s.steps = 1;
  s.vehicles = {VehicleState{0, 0, 100, 0, 18, 0.3}};
  TargetPrior b;
  b.sensor = Sensor::kBearing;
  b.mean = Vec4(0, 300, 2, 0);
  b.cov = Vec4(100, 100, 1, 1).asDiagonal();
  s.targets = {b};
  // mu_1 = (2, 300); P^- = F P0 F^T + Q: position variance 100 + 1 (dt^2 * 1) + 1 (Q).
  const double dx = 2 - 18, dy = 300, r2 = dx * dx + dy * dy;
  const double hx = -dy / r2, hy = dx / r2;
  const double ppos = 100 + 1 + 1;  // and the x-y cross term is 0
  const double sigma = 10 * M_PI / 180;
  const double expected = 0.5 * std::log(1 + (hx * hx + hy * hy) * ppos / (sigma * sigma));
  EXPECT_NEAR(EvaluatePlan(s, {{0.0}}), expected, 1e-12);
}

TEST(Utility, FastEvaluatorMatchesInformationFormReference) {
  Rng rng(7);
  for (Comm comm : {Comm::kPerfect, Comm::kDirect, Comm::kMultihop}) {
    for (int trial = 0; trial < 20; ++trial) {
      Scenario s = test::RandomScenario(&rng, comm, /*vehicles=*/3, /*targets=*/2,
                                        /*steps=*/10, /*bearing=*/trial % 2 == 1);
      Plan p = test::RandomPlan(s, &rng);
      std::vector<double> fast_t, ref_t;
      UtilityDetails d;
      const double fast = EvaluatePlan(s, p, &d);
      const double ref = ReferenceUtility(s, p, &ref_t);
      ASSERT_GT(ref, 0);
      EXPECT_NEAR(fast, ref, 1e-7 * ref) << CommName(comm) << " trial " << trial;
      for (size_t j = 0; j < ref_t.size(); ++j) EXPECT_NEAR(d.per_target[j], ref_t[j], 1e-7 * ref);
    }
  }
}

TEST(Utility, IncrementalCandidateMatchesFullEvaluation) {
  Rng rng(11);
  for (Comm comm : {Comm::kPerfect, Comm::kDirect, Comm::kMultihop}) {
    Scenario s = test::RandomScenario(&rng, comm, 4, 2, 10, false);
    Plan p = test::RandomPlan(s, &rng);
    UtilityEvaluator ev;
    ASSERT_EQ(ev.Init(s), "");
    ev.SetPlans(p);
    for (int k = 0; k < 4; ++k) {
      Plan q = p;
      q[k] = test::RandomPlan(s, &rng)[k];
      const double cand = ev.EvaluateCandidate(k, q[k].data());
      EXPECT_NEAR(cand, EvaluatePlan(s, q), 1e-12 * std::abs(cand)) << CommName(comm);
      // Candidates leave the cached plans untouched.
      EXPECT_NEAR(ev.Evaluate(), EvaluatePlan(s, p), 1e-12 * std::abs(cand));
    }
  }
}

// The filters run targets side by side (the widest kernel the CPU has) and resume candidates
// from recorded states (docs/planning.md, "Scale"); neither may change a bit of the utility.
TEST(Utility, KernelsAndResumedCandidatesAreBitIdentical) {
  Rng rng(23);
  for (Comm comm : {Comm::kPerfect, Comm::kDirect, Comm::kMultihop}) {
    for (int variant = 0; variant < 2; ++variant) {
      // 11 targets (two groups, the second padded), RSSI and bearings mixed.
      Scenario s = test::RandomScenario(&rng, comm, 5, 7, 10, false);
      const Scenario b = test::RandomScenario(&rng, comm, 1, 4, 10, true);
      s.targets.insert(s.targets.begin() + 3, b.targets.begin(), b.targets.end());
      if (variant == 1) s.listen_radius_m = 500;  // zero rows out of earshot
      const Plan p = test::RandomPlan(s, &rng);
      UtilityEvaluator warm;
      ASSERT_EQ(warm.Init(s), "");
      warm.SetPlans(p);
      for (int k = 0; k < 5; ++k) {
        std::vector<double> base = test::RandomPlan(s, &rng)[k];
        for (int probe = -1; probe < s.steps; ++probe) {
          // The polish's one-coordinate probes (and, every third, a repeat of the base).
          std::vector<double> u = base;
          if (probe >= 0 && probe % 3 != 2) u[probe] += 1e-6;
          const double resumed = warm.EvaluateCandidate(k, u.data());
          UtilityEvaluator fresh;
          ASSERT_EQ(fresh.Init(s), "");
          fresh.SetPlans(p);
          const double first = fresh.EvaluateCandidate(k, u.data());
          UseGenericFilterKernel(true);
          const double generic = fresh.EvaluateCandidate(k, u.data());
          UtilityEvaluator fresh_generic;
          ASSERT_EQ(fresh_generic.Init(s), "");
          fresh_generic.SetPlans(p);
          const double generic_first = fresh_generic.EvaluateCandidate(k, u.data());
          UseGenericFilterKernel(false);
          EXPECT_EQ(resumed, first) << CommName(comm) << " slot " << k << " probe " << probe;
          EXPECT_EQ(generic, first) << CommName(comm) << " slot " << k << " probe " << probe;
          EXPECT_EQ(generic_first, first) << CommName(comm) << " slot " << k;
          Plan q = p;
          q[k] = u;
          EXPECT_NEAR(first, EvaluatePlan(s, q), 1e-12 * std::abs(first));
        }
      }
      UseGenericFilterKernel(true);
      const double generic = EvaluatePlan(s, p);
      UseGenericFilterKernel(false);
      EXPECT_EQ(generic, EvaluatePlan(s, p)) << CommName(comm);
    }
  }
}

TEST(Utility, InlinedRssiRowsMatchTheModel) {
  Rng rng(19);
  Scenario s = test::RandomScenario(&rng, Comm::kPerfect, 1, 1, 1, false);
  s.measurements_per_step = 5;
  for (int trial = 0; trial < 200; ++trial) {
    s.vehicles[0].x_m = rng.Uniform(-900, 900);
    s.vehicles[0].y_m = rng.Uniform(-900, 900);
    s.vehicles[0].z_m = trial % 7 == 0 ? 0.0 : rng.Uniform(0, 150);  // down to the 1 m floor
    s.targets[0].mean[0] = trial % 7 == 0 ? s.vehicles[0].x_m + 18 : rng.Uniform(-900, 900);
    s.targets[0].mean[1] = trial % 7 == 0 ? s.vehicles[0].y_m : rng.Uniform(-900, 900);
    s.targets[0].mean[3] = rng.Uniform(2, 5);
    s.listen_radius_m = trial % 2 ? 800 : 0;
    UtilityEvaluator ev;
    ASSERT_EQ(ev.Init(s), "");
    const double u = 0.0;
    ev.SetPlan(0, &u);
    const Vec4 h = ScaledRow(s, s.targets[0], s.targets[0].mean, ev.position(0, 0));
    const UtilityDetails d = ev.Details();
    // One step, perfect comm: J = 1/2 log(1 + h P^- h^T).
    const Mat4 p = s.targets[0].cov + Mat4(s.rssi_q_diag.asDiagonal());
    EXPECT_NEAR(d.utility, 0.5 * std::log1p(h.dot(p * h)), 1e-11 * (1 + d.utility)) << trial;
  }
}

TEST(Utility, IncrementalRoutesMatchDijkstraOnRelayChains) {
  // Vehicles strung out 350-2000 m from the base so most deliveries need relays; every slot in
  // turn is the candidate, checked against the reference (RouteSolver::Solve on all positions).
  Rng rng(13);
  int relayed = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Scenario s = test::RandomScenario(&rng, Comm::kMultihop, 5, 1, 10, false);
    for (int n = 0; n < 5; ++n) {
      s.vehicles[n].x_m = 350.0 * (n + 1) + rng.Uniform(-150, 150);
      s.vehicles[n].y_m = rng.Uniform(-200, 200);
    }
    Plan p = test::RandomPlan(s, &rng);
    UtilityEvaluator ev;
    ASSERT_EQ(ev.Init(s), "");
    ev.SetPlans(p);
    for (int k : {4, 0, 2, 2, 1, 3}) {
      Plan q = p;
      q[k] = test::RandomPlan(s, &rng)[k];
      const double cand = ev.EvaluateCandidate(k, q[k].data());
      const double ref = ReferenceUtility(s, q);
      EXPECT_NEAR(cand, ref, 1e-9 * std::max(1.0, ref)) << "trial " << trial << " slot " << k;
      if (rng.Uniform() < 0.5) {
        p = q;
        ev.SetPlan(k, q[k].data());
      }
    }
    const UtilityDetails d = ev.Details();
    for (const auto& row : d.hops)
      for (int h : row) relayed += h > 1;
  }
  EXPECT_GT(relayed, 100);  // the routes really relay
}

TEST(Utility, ListedSubsetIsTheUtilityOfThoseVehicles) {
  Rng rng(3);
  Scenario s = test::RandomScenario(&rng, Comm::kMultihop, 3, 1, 8, false);
  Plan p = test::RandomPlan(s, &rng);
  UtilityEvaluator ev;
  ASSERT_EQ(ev.Init(s, {2, 0}), "");
  ev.SetPlans(p);
  Scenario sub = s;
  sub.vehicles = {s.vehicles[2], s.vehicles[0]};
  EXPECT_NEAR(ev.Evaluate(), EvaluatePlan(sub, {p[2], p[0]}), 1e-12);
}

// J of the vehicles in `set` (each flying its plan) under direct communication.
double SetUtility(const Scenario& s, const Plan& p, const std::vector<int>& set) {
  if (set.empty()) return 0.0;
  UtilityEvaluator ev;
  EXPECT_EQ(ev.Init(s, set), "");
  ev.SetPlans(p);
  return ev.Evaluate();
}

TEST(Utility, SubmodularWithDirectCommunication) {
  // rho_j(S) >= rho_j(T) for S subset of T, j not in T (eq. 3.9), on random sets of trajectories.
  Rng rng(5);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Scenario s = test::RandomScenario(&rng, Comm::kDirect, 5, 2, 6, trial % 3 == 0);
    Plan p = test::RandomPlan(s, &rng);
    const int j = rng.Index(5);
    std::vector<int> t_set, s_set;
    for (int n = 0; n < 5; ++n) {
      if (n == j || rng.Uniform() < 0.4) continue;
      t_set.push_back(n);
      if (rng.Uniform() < 0.5) s_set.push_back(n);
    }
    auto with = [&](std::vector<int> v) {
      v.push_back(j);
      return v;
    };
    const double rho_s = SetUtility(s, p, with(s_set)) - SetUtility(s, p, s_set);
    const double rho_t = SetUtility(s, p, with(t_set)) - SetUtility(s, p, t_set);
    EXPECT_GE(rho_s, rho_t - 1e-9) << "trial " << trial;
    ++checked;
  }
  EXPECT_EQ(checked, 60);
}

TEST(Utility, MultihopCounterExampleBreaksSubmodularity) {
  // Eq. 3.10-3.14: disc links of radius r0; base, 1, 2, 3 spaced r0 apart on a line. Vehicle 3
  // adds nothing to {1} (no route) but completes the chain for {1, 2}.
  const double r0 = 300;
  Scenario s;
  s.comm = Comm::kMultihop;
  s.link = models::LinkModel::Disc(r0);
  s.base = Vec3(0, 0, 100);
  s.steps = 1;
  for (int i = 1; i <= 3; ++i) s.vehicles.push_back(VehicleState{i * r0, 0, 100, 0, 0, 0.3});
  TargetPrior e;
  e.mean = Vec4(700, 200, 11.5, 3.5);
  e.cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  s.targets = {e};
  const Plan p = {{0.0}, {0.0}, {0.0}};
  const double rho_s = SetUtility(s, p, {0, 2}) - SetUtility(s, p, {0});
  const double rho_t = SetUtility(s, p, {0, 1, 2}) - SetUtility(s, p, {0, 1});
  EXPECT_EQ(rho_s, 0.0);
  EXPECT_GT(rho_t, 0.1);
  EXPECT_LT(rho_s, rho_t);  // submodularity fails
  UtilityEvaluator ev;
  ASSERT_EQ(ev.Init(s), "");
  ev.SetPlans(p);
  const UtilityDetails d = ev.Details();
  EXPECT_EQ(d.hops[2][0], 3);
}

TEST(Utility, BadInputsGiveAnErrorNotACrash) {
  Rng rng(1);
  Scenario good = test::RandomScenario(&rng, Comm::kDirect, 2, 1, 5, false);
  Plan p = test::RandomPlan(good, &rng);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::string err;

  Scenario s = good;
  s.vehicles[1].x_m = nan;
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, p, nullptr, &err)));
  EXPECT_NE(err.find("non-finite"), std::string::npos) << err;

  s = good;
  s.targets[0].mean[1] = nan;
  err.clear();
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, p, nullptr, &err)));
  EXPECT_FALSE(err.empty());

  s = good;
  s.targets[0].cov(0, 0) = -1;
  err.clear();
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, p, nullptr, &err)));
  EXPECT_NE(err.find("positive definite"), std::string::npos) << err;

  s = good;
  s.targets[0].cov(0, 1) = 5;  // not symmetric
  err.clear();
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, p, nullptr, &err)));
  EXPECT_FALSE(err.empty());

  s = good;
  s.vehicles.clear();
  err.clear();
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, {}, nullptr, &err)));
  EXPECT_EQ(err, "no vehicles");

  s = good;
  err.clear();
  Plan bad = p;
  bad[0][2] = nan;
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, bad, nullptr, &err)));
  EXPECT_FALSE(err.empty());
  bad = p;
  bad[1].pop_back();
  err.clear();
  EXPECT_TRUE(std::isnan(EvaluatePlan(s, bad, nullptr, &err)));
  EXPECT_FALSE(err.empty());

  UtilityEvaluator ev;
  EXPECT_FALSE(ev.Init(good, {0, 0}).empty());
  EXPECT_FALSE(ev.Init(good, {5}).empty());
}

TEST(Utility, IllConditionedPriorStaysFinite) {
  // Thesis P0 spans 11 orders of magnitude; a long horizon right over the emitter.
  Scenario s;
  s.comm = Comm::kPerfect;
  s.steps = 64;
  s.vehicles = {VehicleState{-500, 0, 100, 0, 18, 0.3}};
  TargetPrior e;
  e.mean = Vec4(0, 0, 11.5, 3.5);
  e.cov = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  s.targets = {e};
  Plan p = {std::vector<double>(64, 0.0)};
  const double fast = EvaluatePlan(s, p), ref = ReferenceUtility(s, p);
  EXPECT_TRUE(std::isfinite(fast));
  EXPECT_NEAR(fast, ref, 1e-6 * ref);
}

}  // namespace
}  // namespace meshsense::planning

namespace meshsense::planning {
namespace {

TEST(Rollout, MatchesTheExactUnicycleStep) {
  Rng rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    VehicleState v{rng.Uniform(-500, 500), rng.Uniform(-500, 500), 100,
                   rng.Uniform(-4, 4),     rng.Uniform(10, 20),    0.4};
    std::vector<double> u(64);
    for (int t = 0; t < 64; ++t) u[t] = t % 7 == 0 ? 0.0 : rng.Uniform(-0.4, 0.4);
    u[5] = u[4];  // repeated turn rates take the cached path
    std::vector<Vec3> out(64);
    Rollout(v, u.data(), 64, 1.0, out.data());
    models::Pose2 p{v.x_m, v.y_m, v.psi_rad};
    for (int t = 0; t < 64; ++t) {
      p = models::UnicycleStep(p, u[t], v.v0_mps, 1.0);
      EXPECT_NEAR(out[t][0], p.x_m, 1e-9);
      EXPECT_NEAR(out[t][1], p.y_m, 1e-9);
      EXPECT_EQ(out[t][2], 100);
    }
    const VehicleState end = Advance(v, u.data(), 64, 1.0);
    EXPECT_NEAR(end.x_m, out[63][0], 1e-9);
  }
}

}  // namespace
}  // namespace meshsense::planning
