#include "common/estimation/batch.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Eigenvalues>

namespace meshsense::estimation {

namespace {
constexpr double kInvLn10 = 0.434294481903251827651;
constexpr double kMinR2 = models::kMinRangeM * models::kMinRangeM;

// rho(s) and d sqrt(rho(e^2)) / de * sign... : returns the robustified residual and the factor
// that multiplies de/dx.
inline void Robustify(RobustLoss loss, double c, double e, double* er, double* f) {
  const double s = e * e;
  const double c2 = c * c;
  switch (loss) {
    case RobustLoss::kNone:
      *er = e;
      *f = 1.0;
      return;
    case RobustLoss::kHuber:
      if (s <= c2) {
        *er = e;
        *f = 1.0;
      } else {
        const double ae = std::abs(e);
        const double rho = 2.0 * c * ae - c2;
        const double sr = std::sqrt(rho);
        *er = e > 0 ? sr : -sr;
        *f = c / sr;  // rho'(s) |e| / sqrt(rho) with rho' = c / |e|
      }
      return;
    case RobustLoss::kCauchy: {
      if (s < 1e-16) {
        *er = e;
        *f = 1.0;
        return;
      }
      const double rho = c2 * std::log1p(s / c2);
      const double sr = std::sqrt(rho);
      *er = e > 0 ? sr : -sr;
      *f = std::abs(e) / ((1.0 + s / c2) * sr);
      return;
    }
  }
}
}  // namespace

bool RssiResidual::Evaluate(double const* const* parameters, double* residuals,
                            double** jacobians) const {
  const double* x = parameters[0];
  const double dx = x[0] - s_[0], dy = x[1] - s_[1];
  const double r2 = std::max(kMinR2, dx * dx + dy * dy + s_[2] * s_[2]);
  const double l10 = 0.5 * kInvLn10 * std::log(r2);  // log10(r)
  residuals[0] = (x[2] - 10.0 * x[3] * l10 - z_) * w_;
  if (jacobians && jacobians[0]) {
    const double k = -10.0 * kInvLn10 * x[3] / r2 * w_;
    jacobians[0][0] = k * dx;
    jacobians[0][1] = k * dy;
    jacobians[0][2] = w_;
    jacobians[0][3] = -10.0 * l10 * w_;
  }
  return true;
}

RssiBatchCost::RssiBatchCost(const double* sx, const double* sy, const double* sz, const double* z,
                             const double* w, int n, RobustLoss loss, double scale)
    : sx_(sx), sy_(sy), sz_(sz), z_(z), w_(w), n_(n), loss_(loss), c_(scale) {
  set_num_residuals(n);
  mutable_parameter_block_sizes()->push_back(4);
}

bool RssiBatchCost::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  const double* x = parameters[0];
  const double ex = x[0], ey = x[1], kappa = x[2], alpha = x[3];
  double* jac = (jacobians && jacobians[0]) ? jacobians[0] : nullptr;
  const double ka = -10.0 * kInvLn10 * alpha;
  for (int i = 0; i < n_; ++i) {
    const double dx = ex - sx_[i], dy = ey - sy_[i];
    const double r2 = std::max(kMinR2, dx * dx + dy * dy + sz_[i] * sz_[i]);
    const double l10 = 0.5 * kInvLn10 * std::log(r2);
    const double w = w_[i];
    const double e = (kappa - 10.0 * alpha * l10 - z_[i]) * w;
    double f = 1.0;
    if (loss_ == RobustLoss::kNone) {
      residuals[i] = e;
    } else {
      Robustify(loss_, c_, e, &residuals[i], &f);
    }
    if (jac) {
      const double fw = f * w;
      const double k = ka / r2 * fw;
      double* row = jac + 4 * i;
      row[0] = k * dx;
      row[1] = k * dy;
      row[2] = fw;
      row[3] = -10.0 * l10 * fw;
    }
  }
  return true;
}

size_t BatchSmoother::KeyHash::operator()(const Key& k) const {
  uint64_t h = k.seq * 0x9E3779B97F4A7C15ull ^ (static_cast<uint64_t>(k.vehicle) << 1);
  h ^= h >> 31;
  return static_cast<size_t>(h * 0xBF58476D1CE4E5B9ull);
}

BatchSmoother::BatchSmoother(const BatchOptions& options)
    : options_(options), prior_cov_(options.p0) {}

BatchSmoother::~BatchSmoother() = default;

BatchSmoother::AddResult BatchSmoother::Add(const RssiMeasurement& m) {
  if (!ValidRssiInput(m.rssi_dbm, m.sensor) || !std::isfinite(m.r_db2) || m.r_db2 < 0) {
    ++invalid_;
    return AddResult::kInvalid;
  }
  if (!keys_.insert(Key{m.vehicle, m.seq}).second) {
    ++duplicates_;
    return AddResult::kDuplicate;
  }
  if (!meas_.empty()) {
    const auto& b = meas_.back();
    if (std::make_pair(b.vehicle, b.seq) > std::make_pair(m.vehicle, m.seq)) sorted_ = false;
  }
  meas_.push_back(m);
  return AddResult::kAdded;
}

bool BatchSmoother::Contains(uint32_t vehicle, uint64_t seq) const {
  return keys_.count(Key{vehicle, seq}) > 0;
}

Status BatchSmoother::SetPrior(const Vec4& mean) { return SetPrior(mean, options_.p0); }

Status BatchSmoother::SetPrior(const Vec4& mean, const Mat4& cov) {
  if (!ValidGaussian(mean, cov)) return Status::kInvalidInput;
  prior_mean_ = mean;
  prior_cov_ = 0.5 * (cov + cov.transpose());
  has_prior_mean_ = true;
  return Status::kOk;
}

Status BatchSmoother::SetInitialGuess(const Vec4& x) {
  if (!x.allFinite()) return Status::kInvalidInput;
  guess_ = x;
  has_guess_ = true;
  return Status::kOk;
}

void BatchSmoother::Clear() {
  meas_.clear();
  keys_.clear();
  sorted_ = true;
}

void BatchSmoother::PrepareArrays() {
  if (!sorted_) {
    std::sort(meas_.begin(), meas_.end(), [](const RssiMeasurement& a, const RssiMeasurement& b) {
      return a.vehicle != b.vehicle ? a.vehicle < b.vehicle : a.seq < b.seq;
    });
    sorted_ = true;
  }
  const size_t n = meas_.size();
  sx_.resize(n);
  sy_.resize(n);
  sz_.resize(n);
  z_.resize(n);
  w_.resize(n);
  const double w0 = 1.0 / std::sqrt(options_.r_db2);
  for (size_t i = 0; i < n; ++i) {
    const auto& m = meas_[i];
    sx_[i] = m.sensor[0];
    sy_[i] = m.sensor[1];
    sz_[i] = m.sensor[2];
    z_[i] = m.rssi_dbm;
    w_[i] = m.r_db2 > 0 ? 1.0 / std::sqrt(m.r_db2) : w0;
  }
}

Mat4 BatchSmoother::InformationMatrix(const Vec4& x) const {
  // Gauss-Newton information J^T J at x (robust weights included) plus the prior's.
  Mat4 info = Mat4::Zero();
  RssiBatchCost cost(sx_.data(), sy_.data(), sz_.data(), z_.data(), w_.data(),
                     static_cast<int>(sx_.size()), options_.loss, options_.loss_scale);
  std::vector<double> r(sx_.size()), j(4 * sx_.size());
  const double* params[1] = {x.data()};
  double* jacs[1] = {j.data()};
  if (!sx_.empty()) cost.Evaluate(params, r.data(), jacs);
  for (size_t i = 0; i < sx_.size(); ++i) {
    const Eigen::Map<const Eigen::RowVector4d> row(&j[4 * i]);
    info.noalias() += row.transpose() * row;
  }
  if (options_.use_prior) info += prior_cov_.inverse();
  return info;
}

bool BatchSmoother::ComputeCovariance(void* problem_ptr, double* x, Mat4* cov, bool* fallback) {
  auto* problem = static_cast<ceres::Problem*>(problem_ptr);
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  copt.null_space_rank = 0;
  copt.min_reciprocal_condition_number = 1e-14;
  copt.num_threads = 1;
  ceres::Covariance covariance(copt);
  std::vector<std::pair<const double*, const double*>> blocks = {{x, x}};
  if (covariance.Compute(blocks, problem)) {
    Mat4 c;
    if (covariance.GetCovarianceBlock(x, x, c.data()) && SymmetrizeAndCheck<4>(&c)) {
      *cov = c;
      *fallback = false;
      return true;
    }
  }
  // Fallback: eigen-decomposition of the information matrix, eigenvalues floored relative to the
  // largest, so unobservable directions get a large (not infinite, not zero) variance.
  const Mat4 info = InformationMatrix(Eigen::Map<const Vec4>(x));
  Eigen::SelfAdjointEigenSolver<Mat4> es(0.5 * (info + info.transpose()));
  if (es.info() != Eigen::Success) return false;
  const Vec4 ev = es.eigenvalues();
  const double floor = std::max(1e-300, ev.cwiseAbs().maxCoeff() * 1e-14);
  const Vec4 inv = ev.cwiseMax(floor).cwiseInverse();
  Mat4 c = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
  if (!SymmetrizeAndCheck<4>(&c)) return false;
  *cov = c;
  *fallback = true;
  return true;
}

BatchSummary BatchSmoother::Solve() {
  BatchSummary out;
  out.measurements = static_cast<int>(meas_.size());
  if (meas_.empty() && !options_.use_prior) {
    out.status = Status::kNotInitialized;
    out.mean = last_.mean;
    out.covariance = last_.covariance;
    last_ = out;
    return out;
  }
  PrepareArrays();

  Vec4 x = has_guess_ ? guess_
           : (last_.status == Status::kOk || last_.status == Status::kNoConvergence ||
              last_.status == Status::kRankDeficient)
               ? last_.mean
               : prior_mean_;
  has_guess_ = false;
  x[3] = std::clamp(x[3], options_.alpha_min, options_.alpha_max);

  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.enable_fast_removal = false;
  ceres::Problem problem(popt);
  const int n = static_cast<int>(meas_.size());
  if (options_.single_block) {
    if (n > 0) {
      problem.AddResidualBlock(new RssiBatchCost(sx_.data(), sy_.data(), sz_.data(), z_.data(),
                                                 w_.data(), n, options_.loss, options_.loss_scale),
                               nullptr, x.data());
    }
  } else {
    for (int i = 0; i < n; ++i) {
      ceres::LossFunction* loss = nullptr;
      if (options_.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(options_.loss_scale);
      if (options_.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(options_.loss_scale);
      problem.AddResidualBlock(new RssiResidual(z_[i], Vec3(sx_[i], sy_[i], sz_[i]), 1.0 / w_[i]),
                               loss, x.data());
    }
  }
  if (options_.use_prior) {
    // Square-root information: r = L^-1 (x - x0) with P0 = L L^T, so |r|^2 = d^T P0^-1 d.
    Eigen::LLT<Mat4> llt(prior_cov_);
    const Mat4 s = llt.matrixL().solve(Mat4::Identity());
    problem.AddResidualBlock(new ceres::NormalPrior(s, prior_mean_), nullptr, x.data());
  }
  problem.SetParameterLowerBound(x.data(), 3, options_.alpha_min);
  problem.SetParameterUpperBound(x.data(), 3, options_.alpha_max);

  ceres::Solver::Options sopt;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  sopt.num_threads = 1;
  sopt.max_num_iterations = options_.max_iterations;
  sopt.function_tolerance = options_.function_tolerance;
  sopt.gradient_tolerance = options_.gradient_tolerance;
  sopt.parameter_tolerance = options_.parameter_tolerance;
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);

  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.message = summary.message;
  if (!summary.IsSolutionUsable() || !x.allFinite()) {
    out.status = Status::kNumericalFailure;
    out.mean = last_.mean;
    out.covariance = last_.covariance;
    out.covariance_valid = last_.covariance_valid;
    last_ = out;
    return out;
  }
  out.mean = x;
  out.status =
      summary.termination_type == ceres::CONVERGENCE ? Status::kOk : Status::kNoConvergence;
  if (options_.compute_covariance) {
    Mat4 c;
    bool fallback = false;
    if (ComputeCovariance(&problem, x.data(), &c, &fallback)) {
      out.covariance = c;
      out.covariance_valid = true;
      out.covariance_fallback = fallback;
      if (fallback && out.status == Status::kOk) out.status = Status::kRankDeficient;
    } else {
      out.status = Status::kRankDeficient;
    }
  }
  last_ = out;
  return out;
}

}  // namespace meshsense::estimation
