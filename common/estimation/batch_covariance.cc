// The batch smoother's information and covariance at its solution (docs/estimation.md "Batch
// smoother"): ceres::Covariance on the measurements' J^T J and the prior, with a fallback.
#include <utility>
#include <vector>

#include <ceres/covariance.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <Eigen/Eigenvalues>

#include "common/estimation/batch.h"

namespace meshsense::estimation {

Mat4 BatchSmoother::InformationMatrix(const Vec4& x) const {
  // Gauss-Newton information J^T J of the measurements at x (robust weights included).
  if (sx_.empty()) return Mat4::Zero();
  RssiBatchCost cost(sx_.data(), sy_.data(), sz_.data(), z_.data(), w_.data(),
                     static_cast<int>(sx_.size()), options_.loss, options_.loss_scale);
  return cost.Information(x.data());
}

bool BatchSmoother::ComputeCovariance(const Vec4& x, const Mat4& data_info,
                                      const Mat4& prior_sqrt_info, Mat4* cov,
                                      bool* fallback) const {
  // The covariance depends on the measurements only through J^T J, so ceres::Covariance is run on
  // an information-equivalent problem: one 4-residual block R (x - x*) with R^T R = J^T J (from
  // the eigen-decomposition, which exists even when J^T J is singular), plus the prior block.
  // That gives the same result as on the full problem without Ceres rebuilding and factorising
  // the n x 4 Jacobian (tested in batch_test.cc).
  Mat4 total = data_info;
  if (options_.use_prior) total += prior_sqrt_info.transpose() * prior_sqrt_info;
  Eigen::SelfAdjointEigenSolver<Mat4> total_es(0.5 * (total + total.transpose()));
  if (total_es.info() != Eigen::Success || !total_es.eigenvalues().allFinite()) return false;
  const Vec4 ev = total_es.eigenvalues();
  const double max_ev = ev.cwiseAbs().maxCoeff();
  // Ceres's own test (DENSE_SVD, null_space_rank 0) fails when min / max eigenvalue < 1e-14. Test
  // first, so that Ceres does not log an error for a case that is handled here.
  constexpr double kMinReciprocalCondition = 1e-14;
  if (max_ev > 0 && ev.minCoeff() > kMinReciprocalCondition * max_ev) {
    Eigen::SelfAdjointEigenSolver<Mat4> es(0.5 * (data_info + data_info.transpose()));
    const Mat4 r =
        es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
    Vec4 xs = x;
    ceres::Problem::Options popt;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    problem.AddResidualBlock(new ceres::NormalPrior(r, x), nullptr, xs.data());
    if (options_.use_prior) {
      problem.AddResidualBlock(new ceres::NormalPrior(prior_sqrt_info, prior_mean_), nullptr,
                               xs.data());
    }
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    copt.null_space_rank = 0;
    copt.min_reciprocal_condition_number = kMinReciprocalCondition;
    copt.num_threads = 1;
    ceres::Covariance covariance(copt);
    const std::vector<std::pair<const double*, const double*>> blocks = {{xs.data(), xs.data()}};
    Mat4 c;
    if (covariance.Compute(blocks, &problem) &&
        covariance.GetCovarianceBlock(xs.data(), xs.data(), c.data()) &&
        SymmetrizeAndCheck<4>(&c)) {
      *cov = c;
      *fallback = false;
      return true;
    }
  }
  // Fallback: eigenvalues floored relative to the largest, so unobservable directions get a
  // large (not infinite, not zero) variance.
  if (!(max_ev > 0)) return false;
  const Vec4 inv = ev.cwiseMax(max_ev * kMinReciprocalCondition).cwiseInverse();
  Mat4 c = total_es.eigenvectors() * inv.asDiagonal() * total_es.eigenvectors().transpose();
  if (!SymmetrizeAndCheck<4>(&c)) return false;
  *cov = c;
  *fallback = true;
  return true;
}

}  // namespace meshsense::estimation
