#include "common/models/link.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::models {
namespace {

TEST(LinkModel, ThesisFitValues) {
  const LinkModel m = LinkModel::Thesis();
  EXPECT_NEAR(m.Beta(0), 0.915, 5e-4);
  EXPECT_NEAR(m.Beta(461), 0.415, 1e-12);
  EXPECT_NEAR(m.Beta(600), 0.072, 1e-3);
  EXPECT_EQ(m.Beta(700), 0.0);  // the raw fit is negative past ~650 m: clamped
  EXPECT_NEAR(m.MaxRange(), 650.4, 1.0);
  EXPECT_NEAR(m.Beta(m.MaxRange() - 1), 0.0, 2e-3);
}

TEST(LinkModel, DiscAndPerfect) {
  const LinkModel d = LinkModel::Disc(300);
  EXPECT_EQ(d.Beta(300), 1.0);
  EXPECT_EQ(d.Beta(300.01), 0.0);
  EXPECT_EQ(LinkModel::Perfect().Beta(1e9), 1.0);
}

TEST(RouteSolver, TwoAircraftEq65) {
  // Base at 0, aircraft 1 at 400 m, aircraft 2 at 800 m on a line (2 m antenna height ignored).
  const LinkModel m = LinkModel::Thesis();
  Eigen::Vector3d p[3] = {{0, 0, 0}, {400, 0, 0}, {800, 0, 0}};
  RouteSolver::Result r;
  RouteSolver::Solve(p, 3, m, &r);
  const double b1 = m.Beta(400), b2b = m.Beta(800), b21 = m.Beta(400);
  EXPECT_NEAR(r.beta[1], b1, 1e-15);
  EXPECT_NEAR(r.beta[2], std::max(b2b, b21 * b1), 1e-15);  // eq. 6.5
  EXPECT_EQ(r.Route(2), (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(r.Hops(2), 2);
  RouteSolver::Result d;
  RouteSolver::SolveDirect(p, 3, m, &d);
  EXPECT_EQ(d.beta[2], 0.0);
  EXPECT_EQ(d.Hops(2), -1);
}

TEST(RouteSolver, PicksTheBestOfSeveralRoutes) {
  // Matrix graph: 0-1 0.9, 1-3 0.5, 0-2 0.6, 2-3 0.9, 0-3 0.3. Best to 3: via 2 (0.54) > via 1
  // (0.45).
  const int n = 4;
  double b[n * n] = {};
  auto set = [&](int i, int j, double v) { b[i * n + j] = b[j * n + i] = v; };
  set(0, 1, 0.9);
  set(1, 3, 0.5);
  set(0, 2, 0.6);
  set(2, 3, 0.9);
  set(0, 3, 0.3);
  RouteSolver::Result r;
  RouteSolver::SolveMatrix(b, n, &r);
  EXPECT_NEAR(r.beta[3], 0.54, 1e-15);
  EXPECT_EQ(r.Route(3), (std::vector<int>{3, 2, 0}));
  // Brute force over all simple routes agrees.
  double best = std::max({b[3], b[1 * n + 3] * b[1], b[2 * n + 3] * b[2],
                          b[2 * n + 3] * b[1 * n + 2] * b[1], b[1 * n + 3] * b[1 * n + 2] * b[2]});
  EXPECT_NEAR(r.beta[3], best, 1e-15);
}

TEST(RouteSolver, DiscChainCounterExample) {
  // Eq. 3.10-3.14: r_b1 = r_12 = r_23 = r0; 3 reaches the base only through 2 and 1.
  const LinkModel disc = LinkModel::Disc(100);
  Eigen::Vector3d p[4] = {{0, 0, 0}, {100, 0, 0}, {200, 0, 0}, {300, 0, 0}};
  RouteSolver::Result with2;
  RouteSolver::Solve(p, 4, disc, &with2);
  EXPECT_EQ(with2.beta[3], 1.0);
  Eigen::Vector3d q[3] = {p[0], p[1], p[3]};  // without vehicle 2
  RouteSolver::Result without2;
  RouteSolver::Solve(q, 3, disc, &without2);
  EXPECT_EQ(without2.beta[2], 0.0);
}

TEST(RouteSolver, SolveEqualsTheMatrixOfLinkBetas) {
  // Solve skips erfc for pairs beyond the distance where Beta is exactly 0; the result must equal
  // SolveMatrix on the full matrix of link.Beta values, for the fit and for other offsets.
  for (const LinkModel& link : {LinkModel::Thesis(), LinkModel::Erfc(300, 120, 0.01),
                                LinkModel::Erfc(461, 195, 0.6), LinkModel::Disc(250)}) {
    constexpr int n = 17;
    Eigen::Vector3d p[n];
    for (int i = 0; i < n; ++i) {
      p[i] = Eigen::Vector3d(97.0 * ((i * 37) % 23) - 1100, 89.0 * ((i * 53) % 29) - 1200, 100);
    }
    double b[n * n];
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) b[i * n + j] = i == j ? 0.0 : link.Beta((p[i] - p[j]).norm());
    }
    RouteSolver::Result fast, ref;
    RouteSolver::Solve(p, n, link, &fast);
    RouteSolver::SolveMatrix(b, n, &ref);
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(fast.beta[i], ref.beta[i]) << i;
      EXPECT_EQ(fast.via[i], ref.via[i]) << i;
    }
  }
}

}  // namespace
}  // namespace meshsense::models
