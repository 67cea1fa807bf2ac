#include "common/estimation/batch.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include <ceres/loss_function.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace meshsense::estimation {

namespace {
constexpr double kInvLn10 = 0.434294481903251827651;
constexpr double kMinR2 = models::kMinRangeM * models::kMinRangeM;
}  // namespace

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
  if (summarized_) {
    AddToSummary(m);
    ++count_;
    while (cells_.size() > static_cast<size_t>(std::max(1, options_.max_summary_cells))) Coarsen();
    arrays_valid_ = false;
    return AddResult::kAdded;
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
  ++count_;
  arrays_valid_ = false;
  if (options_.summarize_above > 0 && count_ > static_cast<size_t>(options_.summarize_above)) {
    Summarize();
  }
  return AddResult::kAdded;
}

bool BatchSmoother::Contains(uint32_t vehicle, uint64_t seq) const {
  return keys_.count(Key{vehicle, seq}) > 0;
}

size_t BatchSmoother::CellHash::operator()(const Cell& c) const {
  uint64_t h = static_cast<uint64_t>(c.ix) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<uint64_t>(c.iy) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<uint64_t>(c.iz) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
  return static_cast<size_t>(h);
}

double BatchSmoother::MeasurementWeight(const RssiMeasurement& m) const {
  return 1.0 / (m.r_db2 > 0 ? m.r_db2 : options_.r_db2);
}

BatchSmoother::Cell BatchSmoother::CellOf(const Vec3& p) const {
  // Nested grids: floor(floor(x / c) / 2) == floor(x / 2c), so coarsening merges whole cells.
  return Cell{static_cast<int64_t>(std::floor(p[0] / cell_m_)),
              static_cast<int64_t>(std::floor(p[1] / cell_m_)),
              static_cast<int64_t>(std::floor(p[2] / cell_m_))};
}

void BatchSmoother::AddToSummary(const RssiMeasurement& m) {
  const double w = MeasurementWeight(m);
  Sums& c = cells_[CellOf(m.sensor)];
  c.w += w;
  c.wx += w * m.sensor[0];
  c.wy += w * m.sensor[1];
  c.wz += w * m.sensor[2];
  c.wv += w * m.rssi_dbm;
  c.wvv += w * m.rssi_dbm * m.rssi_dbm;
}

void BatchSmoother::Summarize() {
  summarized_ = true;
  cell_m_ = options_.summary_cell_m > 0 ? options_.summary_cell_m : 1.0;
  for (const auto& m : meas_) AddToSummary(m);
  std::vector<RssiMeasurement>().swap(meas_);  // give the memory back
  std::unordered_set<Key, KeyHash>().swap(keys_);
  sorted_ = true;
  while (cells_.size() > static_cast<size_t>(std::max(1, options_.max_summary_cells))) Coarsen();
  arrays_valid_ = false;
}

void BatchSmoother::Coarsen() {
  std::unordered_map<Cell, Sums, CellHash> merged;
  merged.reserve(cells_.size() / 2 + 1);
  const auto half = [](int64_t i) { return i >= 0 ? i / 2 : -((-i + 1) / 2); };  // floor(i / 2)
  for (const auto& [cell, sums] : cells_) {
    Sums& c = merged[Cell{half(cell.ix), half(cell.iy), half(cell.iz)}];
    c.w += sums.w;
    c.wx += sums.wx;
    c.wy += sums.wy;
    c.wz += sums.wz;
    c.wv += sums.wv;
    c.wvv += sums.wvv;
  }
  cells_.swap(merged);
  cell_m_ *= 2.0;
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
  cells_.clear();
  count_ = 0;
  summarized_ = false;
  cell_m_ = 0;
  scatter_ = 0;
  sorted_ = true;
  arrays_valid_ = false;
  searched_n_ = 0;
}

void BatchSmoother::PrepareArrays() {
  if (arrays_valid_) return;
  arrays_valid_ = true;
  if (summarized_) {
    // One residual per cell at its weighted centroid, in cell order (not arrival order).
    std::vector<std::pair<Cell, const Sums*>> order;
    order.reserve(cells_.size());
    for (const auto& [cell, sums] : cells_) order.emplace_back(cell, &sums);
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
      return std::tie(a.first.ix, a.first.iy, a.first.iz) <
             std::tie(b.first.ix, b.first.iy, b.first.iz);
    });
    const size_t n = order.size();
    sx_.resize(n);
    sy_.resize(n);
    sz_.resize(n);
    z_.resize(n);
    w_.resize(n);
    scatter_ = 0;
    for (size_t i = 0; i < n; ++i) {
      const Sums& c = *order[i].second;
      sx_[i] = c.wx / c.w;
      sy_[i] = c.wy / c.w;
      sz_[i] = c.wz / c.w;
      z_[i] = c.wv / c.w;
      w_[i] = std::sqrt(c.w);
      scatter_ += 0.5 * std::max(0.0, c.wvv - c.wv * c.wv / c.w);
    }
    return;
  }
  scatter_ = 0;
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

namespace {
struct LmRun {
  Vec4 x;
  const RssiBatchCost* dense = nullptr;            // owned by problem
  const RssiCompressedCost* compressed = nullptr;  // owned by problem
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
};

// Gauss-Newton steps on the n residuals (and the prior's), taken without a cost test: next to the
// minimum the cost changes less than its own rounding, so a trust-region method stops wherever
// that first happens; these stop where the gradient vanishes, a point of the problem, not of the
// path to it. Returns the steps taken; none when a step would be large or touch the path-loss
// bounds (the solver's result stands).
int GaussNewtonPolish(const RssiBatchCost& cost, const Mat4* prior_info, const Vec4& prior_mean,
                      double alpha_min, double alpha_max, Vec4* x) {
  constexpr int kMaxSteps = 8;
  int steps = 0;
  while (steps < kMaxSteps) {
    Mat4 h;
    Vec4 g;
    cost.NormalEquations(x->data(), &h, &g, nullptr);
    if (prior_info) {
      h += *prior_info;
      g += *prior_info * (*x - prior_mean);
    }
    const Eigen::LDLT<Mat4> ldlt(h);
    if (ldlt.info() != Eigen::Success) break;
    const Vec4 dx = -ldlt.solve(g);
    const Vec4 next = *x + dx;
    if (!next.allFinite() || dx.head<2>().norm() > 1.0 || next[3] <= alpha_min ||
        next[3] >= alpha_max)
      break;
    *x = next;
    ++steps;
    if (dx.head<2>().norm() < 1e-10) break;
  }
  return steps;
}
}  // namespace

BatchSummary BatchSmoother::Solve() {
  BatchSummary out;
  out.measurements = static_cast<int>(count_);
  if (count_ == 0 && !options_.use_prior) {
    out.status = Status::kNotInitialized;
    out.mean = last_.mean;
    out.covariance = last_.covariance;
    last_ = out;
    return out;
  }
  PrepareArrays();
  const int n = static_cast<int>(sx_.size());  // residuals: measurements or cells
  out.residuals = n;

  const bool have_last = last_.status == Status::kOk || last_.status == Status::kNoConvergence ||
                         last_.status == Status::kRankDeficient;
  Vec4 x0 = has_guess_ ? guess_ : have_last ? last_.mean : prior_mean_;
  has_guess_ = false;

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

  Mat4 prior_sqrt_info = Mat4::Zero();
  if (options_.use_prior) {
    // Square-root information: r = L^-1 (x - x0) with P0 = L L^T, so |r|^2 = d^T P0^-1 d.
    Eigen::LLT<Mat4> llt(prior_cov_);
    prior_sqrt_info = llt.matrixL().solve(Mat4::Identity());
  }

  const auto run_from = [&](const Vec4& start, BatchShape shape) {
    auto r = std::make_unique<LmRun>();
    r->x = start;
    r->x[3] = std::clamp(r->x[3], options_.alpha_min, options_.alpha_max);
    ceres::Problem::Options popt;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.enable_fast_removal = false;
    r->problem = std::make_unique<ceres::Problem>(popt);
    ceres::Problem& problem = *r->problem;
    double* x = r->x.data();
    if (shape == BatchShape::kCompressed && n > 0) {
      auto* cost = new RssiCompressedCost(sx_.data(), sy_.data(), sz_.data(), z_.data(), w_.data(),
                                          n, options_.loss, options_.loss_scale);
      r->compressed = cost;
      problem.AddResidualBlock(cost, nullptr, x);
    } else if (shape == BatchShape::kDenseBlock && n > 0) {
      auto* cost = new RssiBatchCost(sx_.data(), sy_.data(), sz_.data(), z_.data(), w_.data(), n,
                                     options_.loss, options_.loss_scale);
      r->dense = cost;
      problem.AddResidualBlock(cost, nullptr, x);
    } else if (shape == BatchShape::kPerMeasurement) {
      for (int i = 0; i < n; ++i) {
        ceres::LossFunction* loss = nullptr;
        if (options_.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(options_.loss_scale);
        if (options_.loss == RobustLoss::kCauchy) {
          loss = new ceres::CauchyLoss(options_.loss_scale);
        }
        problem.AddResidualBlock(new RssiResidual(z_[i], Vec3(sx_[i], sy_[i], sz_[i]), 1.0 / w_[i]),
                                 loss, x);
      }
    }
    if (options_.use_prior) {
      problem.AddResidualBlock(new ceres::NormalPrior(prior_sqrt_info, prior_mean_), nullptr, x);
    }
    problem.SetParameterLowerBound(x, 3, options_.alpha_min);
    problem.SetParameterUpperBound(x, 3, options_.alpha_max);
    ceres::Solve(sopt, &problem, &r->summary);
    return r;
  };
  const auto better = [](const std::unique_ptr<LmRun>& a, const std::unique_ptr<LmRun>& b) {
    if (!b) return true;
    const bool ua = a->summary.IsSolutionUsable() && a->x.allFinite();
    const bool ub = b->summary.IsSolutionUsable() && b->x.allFinite();
    if (ua != ub) return ua;
    return a->summary.final_cost < b->summary.final_cost;
  };

  std::unique_ptr<LmRun> best = run_from(x0, options_.shape);
  out.starts = 1;
  out.initial_cost = best->summary.initial_cost + scatter_;
  // Per measurement, with the spread inside the cells that the cell residuals omit.
  const auto misfit = [&](const LmRun& r) {
    return count_ > 0 ? 2.0 * (r.summary.final_cost + scatter_) / static_cast<double>(count_) : 0.0;
  };
  const bool due = searched_n_ == 0 || count_ >= 2 * searched_n_;
  if (options_.global_search && n > 0 &&
      (due || misfit(*best) > options_.misfit_threshold || !best->summary.IsSolutionUsable())) {
    searched_n_ = count_;
    out.searched = true;
    for (const Vec4& s : GridStarts(options_.search_starts)) {
      std::unique_ptr<LmRun> r = run_from(s, options_.shape);
      ++out.starts;
      if (better(r, best)) best = std::move(r);
    }
  }

  const int iterations = static_cast<int>(best->summary.iterations.size());
  int polish_iterations = 0;
  if (options_.polish && n > 0 && best->summary.IsSolutionUsable() && best->x.allFinite()) {
    // On one residual per measurement: the compressed block's sums cancel to ~1e-9 of the cost,
    // which leaves the flattest direction (position traded against kappa and alpha) undetermined
    // to micrometres; the normal equations of the n residuals are not.
    const RssiBatchCost full(sx_.data(), sy_.data(), sz_.data(), z_.data(), w_.data(), n,
                             options_.loss, options_.loss_scale);
    const Mat4 prior_info = prior_sqrt_info.transpose() * prior_sqrt_info;
    polish_iterations =
        GaussNewtonPolish(full, options_.use_prior ? &prior_info : nullptr, prior_mean_,
                          options_.alpha_min, options_.alpha_max, &best->x);
  }

  const ceres::Solver::Summary& summary = best->summary;
  out.iterations = iterations + polish_iterations;
  out.final_cost = summary.final_cost + scatter_;
  out.message = summary.message;
  if (!summary.IsSolutionUsable() || !best->x.allFinite()) {
    out.status = Status::kNumericalFailure;
    out.mean = last_.mean;
    out.covariance = last_.covariance;
    out.covariance_valid = last_.covariance_valid;
    last_ = out;
    return out;
  }
  out.mean = best->x;
  out.status =
      summary.termination_type == ceres::CONVERGENCE ? Status::kOk : Status::kNoConvergence;
  if (options_.compute_covariance) {
    Mat4 c;
    bool fallback = false;
    // The data information at the solution, reusing the solver's cost function (and its cached
    // logarithms) when there is one.
    const Mat4 data_info = best->compressed ? best->compressed->Information(best->x.data())
                           : best->dense    ? best->dense->Information(best->x.data())
                                            : InformationMatrix(best->x);
    if (ComputeCovariance(best->x, data_info, prior_sqrt_info, &c, &fallback)) {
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
