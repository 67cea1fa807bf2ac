#include "common/planning/full_mi.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "common/models/rssi.h"
#include "common/planning/test/test_scenarios.h"
#include "common/planning/utility.h"

namespace meshsense::planning {
namespace {

// Problem 1 by brute force: every erasure pattern separately, information form, Cholesky log det.
double BruteForceFullMi(const Scenario& s, const Plan& plan) {
  const int nv = static_cast<int>(s.vehicles.size()), T = s.steps, slots = nv * T;
  std::vector<std::vector<Vec3>> pos(nv, std::vector<Vec3>(T));
  for (int n = 0; n < nv; ++n) Rollout(s.vehicles[n], plan[n].data(), T, s.dt_s, pos[n].data());
  std::vector<double> beta(slots);
  for (int t = 0; t < T; ++t) {
    std::vector<Vec3> at(nv);
    for (int n = 0; n < nv; ++n) at[n] = pos[n][t];
    DeliveryProbabilities(s, at.data(), nv, &beta[t * nv]);
  }
  auto logdet = [](const Mat4& m) {
    Eigen::LLT<Mat4> l(m);
    return 2.0 * l.matrixL().toDenseMatrix().diagonal().array().log().sum();
  };
  const Mat4 q = s.rssi_q_diag.asDiagonal();
  const double r = s.rssi_sigma_db * s.rssi_sigma_db;
  double total = 0;
  for (const TargetPrior& target : s.targets) {
    for (int b = 0; b < (1 << slots); ++b) {
      double prob = 1, mi = 0;
      Mat4 m = target.cov.inverse();
      for (int t = 0; t < T; ++t) {
        const Mat4 m_minus = (m.inverse() + q).inverse();
        Mat4 m_plus = m_minus;
        for (int n = 0; n < nv; ++n) {
          const int i = t * nv + n;
          const bool got = (b >> i) & 1;
          prob *= got ? beta[i] : 1 - beta[i];
          if (got) {
            const Eigen::RowVector4d h = models::RssiJacobian(target.mean, pos[n][t]);
            m_plus += h.transpose() * h * (s.measurements_per_step / r);
          }
        }
        mi += 0.5 * (logdet(m_plus) - logdet(m_minus));
        m = m_plus;
      }
      total += prob * mi;
    }
  }
  return total;
}

TEST(FullMutualInformation, MatchesBruteForceEnumeration) {
  Rng rng(21);
  for (int trial = 0; trial < 6; ++trial) {
    Scenario s =
        test::RandomScenario(&rng, trial % 2 ? Comm::kMultihop : Comm::kDirect, 3, 2, 3, false);
    Plan p = test::RandomPlan(s, &rng);
    const double fast = FullMutualInformation(s, p);
    const double brute = BruteForceFullMi(s, p);
    EXPECT_NEAR(fast, brute, 1e-7 * brute) << "trial " << trial;
  }
}

TEST(FullMutualInformation, EqualsModifiedWhenEveryBetaIsZeroOrOne) {
  Rng rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    // Perfect links (all 1), then disc links where some vehicles are out of range (0 or 1).
    const bool disc = trial % 2 == 1;
    Scenario s = test::RandomScenario(&rng, disc ? Comm::kMultihop : Comm::kPerfect, 3, 2, 3,
                                      trial % 4 == 1);
    if (disc) s.link = models::LinkModel::Disc(450);
    Plan p = test::RandomPlan(s, &rng);
    UtilityDetails d;
    const double j2 = EvaluatePlan(s, p, &d);
    const double j1 = FullMutualInformation(s, p);
    EXPECT_NEAR(j1, j2, 1e-9 * j2) << "trial " << trial;
    if (disc) {
      for (const auto& row : d.beta)
        for (double b : row) EXPECT_TRUE(b == 0.0 || b == 1.0);
    }
  }
}

TEST(FullMutualInformation, BelowModifiedWithoutProcessNoise) {
  // With Q = 0 the utility is 1/2 log det(M_0 + sum b A) / det M_0, concave in b: Jensen gives
  // J1 <= J2, equality only when the betas are 0 or 1.
  Rng rng(9);
  for (int trial = 0; trial < 10; ++trial) {
    Scenario s = test::RandomScenario(&rng, Comm::kDirect, 3, 1, 3, false);
    s.rssi_q_diag.setZero();
    Plan p = test::RandomPlan(s, &rng);
    EXPECT_LE(FullMutualInformation(s, p), EvaluatePlan(s, p) + 1e-12);
  }
}

TEST(FullMutualInformation, RejectsBadInputAndLargeCases) {
  Rng rng(2);
  Scenario s = test::RandomScenario(&rng, Comm::kDirect, 3, 1, 8, false);
  Plan p = test::RandomPlan(s, &rng);
  std::string err;
  EXPECT_TRUE(std::isnan(FullMutualInformation(s, p, nullptr, &err)));  // 24 slots
  EXPECT_FALSE(err.empty());
  s.steps = 3;
  for (auto& u : p) u.resize(3);
  s.targets[0].cov(2, 2) = 0;
  err.clear();
  EXPECT_TRUE(std::isnan(FullMutualInformation(s, p, nullptr, &err)));
  EXPECT_NE(err.find("positive definite"), std::string::npos);
}

}  // namespace
}  // namespace meshsense::planning
