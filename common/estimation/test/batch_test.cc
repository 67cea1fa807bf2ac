// Ceres batch smoother: Jacobians against automatic and numeric differentiation, truth from
// noiseless data, order independence, duplicate rejection, invalid input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/covariance.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>

#include "common/estimation/batch.h"
#include "common/estimation/batch_cost.h"
#include "common/estimation/random.h"
#include "common/estimation/simulate.h"

namespace meshsense::estimation {
namespace {

const Vec4 kTruth(120.0, -80.0, models::kKappaTruth, models::kAlphaTruth);

std::vector<RssiMeasurement> Flight(double sigma_db, uint64_t seed, double duration_s = 300) {
  Rng rng(seed);
  WaypointOptions wo;
  wo.center = kTruth.head<2>();
  const Trajectory tr = WaypointPattern(wo, models::Pose2{-300, 200, 0.5}, duration_s, 0.2, rng);
  BeaconOptions bo;
  bo.sigma_db = sigma_db;
  bo.vehicle = 3;
  return SimulateBeacons(tr, kTruth, bo, rng);
}

TEST(BatchCost, AnalyticJacobiansMatchAutomaticDifferentiation) {
  const std::vector<Vec3> sensors = {
      {-200, 310, 100}, {0, 0, 100}, {120, -80, 100}, {700, 10, 120}, {5, -600, 100}};
  const double x[4] = {123.0, -45.0, 10.6, 3.48};
  const double* params[1] = {x};
  std::vector<double> sx, sy, sz, z, w;
  for (const Vec3& s : sensors) {
    sx.push_back(s[0]);
    sy.push_back(s[1]);
    sz.push_back(s[2]);
    z.push_back(-70.0 + s[0] * 0.01);
    w.push_back(1.0 / 3.0);
  }
  const int n = static_cast<int>(sensors.size());
  RssiBatchCost batch(sx.data(), sy.data(), sz.data(), z.data(), w.data(), n);
  std::vector<double> rb(n), jb(4 * n);
  double* jbs[1] = {jb.data()};
  ASSERT_TRUE(batch.Evaluate(params, rb.data(), jbs));
  for (int i = 0; i < n; ++i) {
    ceres::AutoDiffCostFunction<RssiResidualFunctor, 1, 4> ad(
        new RssiResidualFunctor{z[i], sx[i], sy[i], sz[i], w[i]});
    RssiResidual an(z[i], sensors[i], 3.0);
    double ra = 0, rn = 0, ja[4], jn[4];
    double* jas[1] = {ja};
    double* jns[1] = {jn};
    ASSERT_TRUE(ad.Evaluate(params, &ra, jas));
    ASSERT_TRUE(an.Evaluate(params, &rn, jns));
    EXPECT_NEAR(rn, ra, 1e-12);
    EXPECT_NEAR(rb[i], ra, 1e-12);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(jn[k], ja[k], 1e-12 * std::max(1.0, std::abs(ja[k]))) << i << " " << k;
      EXPECT_NEAR(jb[4 * i + k], ja[k], 1e-12 * std::max(1.0, std::abs(ja[k]))) << i << " " << k;
    }
  }
}

TEST(BatchCost, CompressedFormHasTheNormalEquationsOfTheFullProblem) {
  // J~^T J~ = J^T J, J~^T e~ = J^T e and |e~| = |e|, with J, e from automatic differentiation.
  const auto ms = Flight(models::kSigmaDb, 12, 60);
  std::vector<double> sx, sy, sz, z, w;
  for (const auto& m : ms) {
    sx.push_back(m.sensor[0]);
    sy.push_back(m.sensor[1]);
    sz.push_back(m.sensor[2]);
    z.push_back(m.rssi_dbm);
    w.push_back(1.0 / 3.0);
  }
  const int n = static_cast<int>(ms.size());
  const double x[4] = {kTruth[0] + 40, kTruth[1] - 25, 11.2, 3.3};
  const double* params[1] = {x};
  Eigen::Matrix4d h = Eigen::Matrix4d::Zero();
  Eigen::Vector4d g = Eigen::Vector4d::Zero();
  double ee = 0;
  for (int i = 0; i < n; ++i) {
    ceres::AutoDiffCostFunction<RssiResidualFunctor, 1, 4> ad(
        new RssiResidualFunctor{z[i], sx[i], sy[i], sz[i], w[i]});
    double e = 0;
    Eigen::RowVector4d j;
    double* js[1] = {j.data()};
    ASSERT_TRUE(ad.Evaluate(params, &e, js));
    h += j.transpose() * j;
    g += j.transpose() * e;
    ee += e * e;
  }
  RssiCompressedCost cost(sx.data(), sy.data(), sz.data(), z.data(), w.data(), n);
  Eigen::Matrix<double, 5, 1> r;
  Eigen::Matrix<double, 5, 4, Eigen::RowMajor> jt;
  double* jts[1] = {jt.data()};
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jts));
  const double tol = 1e-9;
  EXPECT_NEAR((jt.transpose() * jt - h).norm(), 0, tol * h.norm());
  EXPECT_NEAR((jt.transpose() * r - g).norm(), 0, tol * std::max(1.0, g.norm()));
  EXPECT_NEAR(r.squaredNorm(), ee, tol * ee);
  // Cost-only evaluation: the same norm.
  Eigen::Matrix<double, 5, 1> r2;
  ASSERT_TRUE(cost.Evaluate(params, r2.data(), nullptr));
  EXPECT_NEAR(r2.squaredNorm(), ee, tol * ee);
}

TEST(BatchCost, RobustJacobiansMatchNumericDifferentiation) {
  std::vector<double> sx = {-200, 0, 300, 50}, sy = {310, 0, 40, -500}, sz = {100, 100, 100, 120};
  std::vector<double> z = {-95, -40, -62, -130}, w = {1.0 / 3, 1.0 / 3, 1.0 / 3, 1.0 / 3};
  const double x0[4] = {123.0, -45.0, 10.6, 3.48};
  for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kCauchy}) {
    RssiBatchCost cost(sx.data(), sy.data(), sz.data(), z.data(), w.data(), 4, loss, 1.5);
    double r[4], j[16];
    const double* p[1] = {x0};
    double* js[1] = {j};
    ASSERT_TRUE(cost.Evaluate(p, r, js));
    for (int k = 0; k < 4; ++k) {
      double xp[4], xm[4];
      std::copy(x0, x0 + 4, xp);
      std::copy(x0, x0 + 4, xm);
      const double h = 1e-6 * std::max(1.0, std::abs(x0[k]));
      xp[k] += h;
      xm[k] -= h;
      double rp[4], rm[4];
      const double* pp[1] = {xp};
      const double* pm[1] = {xm};
      cost.Evaluate(pp, rp, nullptr);
      cost.Evaluate(pm, rm, nullptr);
      for (int i = 0; i < 4; ++i) {
        const double num = (rp[i] - rm[i]) / (2 * h);
        EXPECT_NEAR(j[4 * i + k], num, 1e-6 * std::max(1.0, std::abs(num))) << i << " " << k;
      }
    }
    // 1/2 |r|^2 is 1/2 sum rho(e^2).
    RssiBatchCost plain(sx.data(), sy.data(), sz.data(), z.data(), w.data(), 4);
    double e[4];
    plain.Evaluate(p, e, nullptr);
    for (int i = 0; i < 4; ++i) {
      const double s = e[i] * e[i], c2 = 1.5 * 1.5;
      const double rho = loss == RobustLoss::kHuber ? (s <= c2 ? s : 2 * 1.5 * std::sqrt(s) - c2)
                                                    : c2 * std::log1p(s / c2);
      EXPECT_NEAR(r[i] * r[i], rho, 1e-12 * std::max(1.0, rho));
    }
  }
}

TEST(BatchSmoother, RecoversTruthFromNoiselessData) {
  BatchOptions o;
  o.use_prior = false;
  BatchSmoother b(o);
  for (const auto& m : Flight(0.0, 7)) ASSERT_EQ(b.Add(m), BatchSmoother::AddResult::kAdded);
  ASSERT_GT(b.size(), 1000u);
  ASSERT_EQ(b.SetInitialGuess(Vec4(kTruth[0] + 150, kTruth[1] - 120, 9.0, 3.0)), Status::kOk);
  const BatchSummary s = b.Solve();
  ASSERT_TRUE(s.status == Status::kOk || s.status == Status::kNoConvergence) << s.message;
  EXPECT_NEAR(s.mean[0], kTruth[0], 1e-4);
  EXPECT_NEAR(s.mean[1], kTruth[1], 1e-4);
  EXPECT_NEAR(s.mean[2], kTruth[2], 1e-5);
  EXPECT_NEAR(s.mean[3], kTruth[3], 1e-6);
  EXPECT_LT(s.final_cost, 1e-12);
}

TEST(BatchSmoother, WithThesisPriorAndNoiseIsCloseToTruth) {
  BatchSmoother b;
  for (const auto& m : Flight(models::kSigmaDb, 8)) b.Add(m);
  ASSERT_EQ(b.SetPrior(Vec4(kTruth[0] - 100, kTruth[1] + 100, 11.5, 3.5)), Status::kOk);
  const BatchSummary s = b.Solve();
  ASSERT_EQ(s.status, Status::kOk) << s.message;
  ASSERT_TRUE(s.covariance_valid);
  EXPECT_FALSE(s.covariance_fallback);
  const double err = (s.mean - kTruth).head<2>().norm();
  const double sd = std::sqrt(s.covariance(0, 0) + s.covariance(1, 1));
  EXPECT_LT(err, 5 * sd);
  EXPECT_LT(err, 20.0);
}

TEST(BatchSmoother, OrderIndependentAndDropsDuplicates) {
  auto ms = Flight(models::kSigmaDb, 9);
  BatchSmoother a, b;
  for (const auto& m : ms) ASSERT_EQ(a.Add(m), BatchSmoother::AddResult::kAdded);
  // Shuffled, with every 10th measurement delivered twice (the second copy with other values).
  Rng rng(3);
  std::vector<size_t> idx(ms.size());
  std::iota(idx.begin(), idx.end(), 0);
  for (size_t i = idx.size() - 1; i > 0; --i) std::swap(idx[i], idx[rng.Next() % (i + 1)]);
  int dup = 0;
  for (size_t k = 0; k < idx.size(); ++k) {
    ASSERT_EQ(b.Add(ms[idx[k]]), BatchSmoother::AddResult::kAdded);
    if (k % 10 == 0) {
      RssiMeasurement copy = ms[idx[k]];
      copy.rssi_dbm += 20;
      EXPECT_EQ(b.Add(copy), BatchSmoother::AddResult::kDuplicate);
      ++dup;
    }
  }
  EXPECT_EQ(b.size(), a.size());
  EXPECT_EQ(b.duplicates(), dup);
  EXPECT_TRUE(b.Contains(3, ms[5].seq));
  EXPECT_FALSE(b.Contains(4, ms[5].seq));
  const Vec4 prior(0, 0, 11.5, 3.5);
  a.SetPrior(prior);
  b.SetPrior(prior);
  const BatchSummary sa = a.Solve(), sb = b.Solve();
  ASSERT_EQ(sa.status, Status::kOk);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(sa.mean[i], sb.mean[i]);  // bit for bit
  EXPECT_EQ(sa.covariance, sb.covariance);
}

TEST(BatchSmoother, AllShapesGiveTheSameSolution) {
  auto ms = Flight(models::kSigmaDb, 10, 120);
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (BatchShape shape : {BatchShape::kCompressed, BatchShape::kPerMeasurement}) {
      BatchOptions o1, o2;
      o1.loss = o2.loss = loss;
      o1.shape = BatchShape::kDenseBlock;
      o2.shape = shape;
      o1.function_tolerance = o2.function_tolerance = 1e-14;
      o1.parameter_tolerance = o2.parameter_tolerance = 1e-14;
      BatchSmoother a(o1), b(o2);
      for (const auto& m : ms) {
        a.Add(m);
        b.Add(m);
      }
      a.SetPrior(Vec4(50, -50, 11.5, 3.5));
      b.SetPrior(Vec4(50, -50, 11.5, 3.5));
      const BatchSummary sa = a.Solve(), sb = b.Solve();
      ASSERT_TRUE(sa.status == Status::kOk || sa.status == Status::kNoConvergence) << sa.message;
      ASSERT_TRUE(sb.status == Status::kOk || sb.status == Status::kNoConvergence) << sb.message;
      EXPECT_NEAR(sa.final_cost, sb.final_cost, 1e-8 * sa.final_cost);
      EXPECT_NEAR((sa.mean - sb.mean).head<2>().norm(), 0, 1e-3);
      if (loss == RobustLoss::kNone) {
        EXPECT_NEAR((sa.covariance - sb.covariance).norm(), 0, 1e-6 * sa.covariance.norm());
      }
    }
  }
}

TEST(BatchSmoother, CovarianceEqualsCeresCovarianceOfTheFullProblem) {
  // The smoother runs ceres::Covariance on an information-equivalent 4-row block; it must equal
  // ceres::Covariance on the problem with one residual block per measurement.
  const auto ms = Flight(models::kSigmaDb, 13, 120);
  BatchSmoother b;
  for (const auto& m : ms) b.Add(m);
  const Vec4 prior(kTruth[0] + 60, kTruth[1] + 60, 11.5, 3.5);
  b.SetPrior(prior);
  const BatchSummary s = b.Solve();
  ASSERT_EQ(s.status, Status::kOk) << s.message;
  Vec4 x = s.mean;
  ceres::Problem problem;
  for (const auto& m : ms) {
    problem.AddResidualBlock(new RssiResidual(m.rssi_dbm, m.sensor, 3.0), nullptr, x.data());
  }
  const Mat4 sqrt_info = RssiTuning::Thesis().p0.diagonal().cwiseSqrt().cwiseInverse().asDiagonal();
  problem.AddResidualBlock(new ceres::NormalPrior(sqrt_info, prior), nullptr, x.data());
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(copt);
  const std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  ASSERT_TRUE(cov.Compute(blocks, &problem));
  Mat4 c;
  ASSERT_TRUE(cov.GetCovarianceBlock(x.data(), x.data(), c.data()));
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(s.covariance(i, j), c(i, j), 1e-6 * std::sqrt(c(i, i) * c(j, j))) << i << j;
    }
  }
}

TEST(BatchSmoother, GlobalSearchEscapesAWrongStart) {
  // Started on the far side of the flight with a prior there, local Levenberg-Marquardt alone
  // stops in a wrong minimum on this flight (seed 16: ~800 m off); the global search finds the
  // truth.
  const auto ms = Flight(models::kSigmaDb, 16, 300);
  const Vec4 wrong(kTruth[0] - 700, kTruth[1] + 600, 11.5, 3.5);
  BatchOptions local;
  local.global_search = false;
  BatchSmoother a(local), b;
  for (const auto& m : ms) {
    a.Add(m);
    b.Add(m);
  }
  a.SetPrior(wrong);
  b.SetPrior(wrong);
  const BatchSummary sa = a.Solve();
  EXPECT_FALSE(sa.searched);
  EXPECT_GT((sa.mean - kTruth).head<2>().norm(), 100.0);
  const BatchSummary s = b.Solve();
  ASSERT_EQ(s.status, Status::kOk) << s.message;
  EXPECT_TRUE(s.searched);
  EXPECT_GT(s.starts, 1);
  EXPECT_LT((s.mean - kTruth).head<2>().norm(), 15.0);
  EXPECT_LT(s.final_cost, sa.final_cost);
  // A second solve with no new data does not search again.
  EXPECT_FALSE(b.Solve().searched);
}

TEST(BatchSmoother, RejectsInvalidMeasurements) {
  BatchSmoother b;
  RssiMeasurement m;
  m.sensor = Vec3(0, 0, 100);
  m.rssi_dbm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(b.Add(m), BatchSmoother::AddResult::kInvalid);
  m.rssi_dbm = -60;
  m.sensor[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(b.Add(m), BatchSmoother::AddResult::kInvalid);
  m.sensor[0] = 0;
  m.r_db2 = -1;
  EXPECT_EQ(b.Add(m), BatchSmoother::AddResult::kInvalid);
  m.r_db2 = 0;
  m.rssi_dbm = 900;
  EXPECT_EQ(b.Add(m), BatchSmoother::AddResult::kInvalid);
  EXPECT_EQ(b.invalid(), 4);
  EXPECT_EQ(b.size(), 0u);
  Mat4 bad = Mat4::Identity();
  bad(2, 2) = 0;
  EXPECT_EQ(b.SetPrior(Vec4::Zero(), bad), Status::kInvalidInput);
  EXPECT_EQ(b.SetInitialGuess(Vec4(std::nan(""), 0, 0, 0)), Status::kInvalidInput);
  // Only the prior: the solution is the prior mean.
  ASSERT_EQ(b.SetPrior(Vec4(5, 6, 11.5, 3.5)), Status::kOk);
  const BatchSummary s = b.Solve();
  EXPECT_EQ(s.status, Status::kOk) << s.message;
  EXPECT_NEAR(s.mean[0], 5, 1e-6);
}

TEST(BatchSmoother, RankDeficientCovarianceFallsBack) {
  // No prior and every measurement from one point: only one combination is observable.
  BatchOptions o;
  o.use_prior = false;
  BatchSmoother b(o);
  Rng rng(1);
  for (uint64_t i = 0; i < 50; ++i) {
    RssiMeasurement m;
    m.seq = i;
    m.sensor = Vec3(0, 0, 100);
    m.rssi_dbm = SimulateRssi(kTruth, m.sensor, 1.0, false, rng);
    b.Add(m);
  }
  b.SetInitialGuess(kTruth);
  const BatchSummary s = b.Solve();
  EXPECT_TRUE(s.mean.allFinite());
  EXPECT_TRUE(s.covariance_valid);
  EXPECT_TRUE(s.covariance_fallback);
  EXPECT_EQ(s.status, Status::kRankDeficient);
}

// Replay determinism rests on this: the batch estimate is a function of the measurements, not of
// the solves that ran before (their timing differs between a mission and its replay).
TEST(BatchSmoother, EstimateDoesNotDependOnTheSolvesBefore) {
  for (uint64_t seed : {21u, 22u, 23u}) {
    const auto ms = Flight(models::kSigmaDb, seed, 240);
    BatchSmoother once, incremental;
    once.SetPrior(Vec4(-300, 200, 11.5, 3.5));
    incremental.SetPrior(Vec4(-300, 200, 11.5, 3.5));
    for (size_t i = 0; i < ms.size(); ++i) {
      once.Add(ms[i]);
      incremental.Add(ms[ms.size() - 1 - i]);  // another arrival order too
      if (i % 97 == 40) incremental.Solve();
    }
    const BatchSummary a = once.Solve(), b = incremental.Solve();
    ASSERT_EQ(a.status, Status::kOk) << a.message;
    ASSERT_EQ(b.status, Status::kOk) << b.message;
    const double d = (a.mean - b.mean).head<2>().norm();
    std::printf("seed %llu: %d measurements, estimates %.3g m apart\n",
                static_cast<unsigned long long>(seed), a.measurements, d);
    EXPECT_LT(d, 1e-9) << "seed " << seed;  // measured 1e-14 to 3e-11 m
  }
}

// The summarised past (batch.h): a long flight in a bounded grid gives the full batch's estimate.
TEST(BatchSmoother, SummarisedPastKeepsTheFullBatchEstimate) {
  for (uint64_t seed : {21u, 22u, 23u}) {
    const auto ms = Flight(models::kSigmaDb, seed, 1800);  // 9000 measurements
    BatchOptions full_o;
    full_o.summarize_above = 0;
    BatchOptions sum_o;
    sum_o.summarize_above = 1000;
    sum_o.max_summary_cells = 2000;
    BatchSmoother full(full_o), sum(sum_o);
    const Vec4 x0(kTruth[0] - 100, kTruth[1] + 100, 11.5, 3.5);
    ASSERT_EQ(full.SetPrior(x0), Status::kOk);
    ASSERT_EQ(sum.SetPrior(x0), Status::kOk);
    for (const auto& m : ms) {
      ASSERT_EQ(full.Add(m), BatchSmoother::AddResult::kAdded);
      ASSERT_EQ(sum.Add(m), BatchSmoother::AddResult::kAdded);
    }
    ASSERT_TRUE(sum.summarized());
    EXPECT_FALSE(full.summarized());
    EXPECT_EQ(sum.size(), ms.size());
    EXPECT_LE(sum.cells(), 2000u);
    const BatchSummary f = full.Solve(), s = sum.Solve();
    ASSERT_EQ(f.status, Status::kOk) << f.message;
    ASSERT_EQ(s.status, Status::kOk) << s.message;
    EXPECT_EQ(s.measurements, static_cast<int>(ms.size()));
    EXPECT_LE(s.residuals, 2000);
    const double sd = std::sqrt(f.covariance(0, 0) + f.covariance(1, 1));
    const double d = (s.mean - f.mean).head<2>().norm();
    std::printf("seed %d cell %.0f m cells %zu: moved %.3f m, sd %.3f m, error %.3f vs %.3f m\n",
                static_cast<int>(seed), sum.cell_size_m(), sum.cells(), d, sd,
                (s.mean - kTruth).head<2>().norm(), (f.mean - kTruth).head<2>().norm());
    EXPECT_LT(d, 0.05 * sd) << "seed " << seed << " cell " << sum.cell_size_m() << " m";
    // The same cost: the cells' residuals plus the spread inside them (which includes the
    // model's variation across a cell, so a little more).
    EXPECT_NEAR(s.final_cost, f.final_cost, 0.05 * f.final_cost);
    EXPECT_NEAR(std::sqrt(s.covariance(0, 0) + s.covariance(1, 1)), sd, 0.05 * sd);
  }
}

TEST(BatchSmoother, SummarisedPastDoesNotDependOnArrivalOrder) {
  const auto ms = Flight(models::kSigmaDb, 24, 1200);
  BatchOptions o;
  o.summarize_above = 300;
  o.max_summary_cells = 250;
  BatchSmoother a(o), b(o);
  for (const auto& m : ms) a.Add(m);
  std::vector<size_t> idx(ms.size());
  std::iota(idx.begin(), idx.end(), 0);
  Rng rng(5);
  for (size_t i = idx.size() - 1; i > 0; --i) std::swap(idx[i], idx[rng.Next() % (i + 1)]);
  for (size_t k = 0; k < idx.size(); ++k) {
    b.Add(ms[idx[k]]);
    if (k % 1000 == 999) b.Solve();  // solves in between change nothing
  }
  ASSERT_TRUE(a.summarized() && b.summarized());
  EXPECT_EQ(a.cells(), b.cells());
  EXPECT_EQ(a.cell_size_m(), b.cell_size_m());
  const Vec4 x0(kTruth[0] + 80, kTruth[1] + 60, 11.5, 3.5);
  a.SetPrior(x0);
  b.SetPrior(x0);
  const BatchSummary sa = a.Solve(), sb = b.Solve();
  ASSERT_EQ(sa.status, Status::kOk);
  EXPECT_LT((sa.mean - sb.mean).head<2>().norm(), 1e-9);
}

TEST(BatchSmoother, SummarisedPastStaysBoundedForHours) {
  // 10 hours at 5 Hz: memory and residuals bounded by the cells, not by the measurements.
  Rng rng(25);
  WaypointOptions wo;
  wo.center = kTruth.head<2>();
  const Trajectory tr = WaypointPattern(wo, models::Pose2{-300, 200, 0.5}, 36000, 0.2, rng);
  BeaconOptions bo;
  bo.sigma_db = models::kSigmaDb;
  BatchSmoother b;  // the defaults fusion runs with
  size_t added = 0;
  for (const auto& m : SimulateBeacons(tr, kTruth, bo, rng)) {
    b.Add(m);
    ++added;
  }
  ASSERT_GT(added, 100000u);
  EXPECT_TRUE(b.summarized());
  EXPECT_EQ(b.size(), added);
  EXPECT_LE(b.cells(), static_cast<size_t>(BatchOptions{}.max_summary_cells));
  const BatchSummary s = b.Solve();
  ASSERT_EQ(s.status, Status::kOk) << s.message;
  EXPECT_LE(s.residuals, BatchOptions{}.max_summary_cells);
  EXPECT_LT((s.mean - kTruth).head<2>().norm(), 5.0);
}
}  // namespace
}  // namespace meshsense::estimation
