#pragma once
/// Batch (smoothing) estimate of one stationary RSSI emitter: all of its measurements at once as
/// a nonlinear least-squares problem on Ceres (thesis ch. 5.2.1, "a batch estimator that processes
/// all of the measurements simultaneously"):
///   min over x = [x, y, kappa, alpha] of
///     1/2 sum_i rho(((h(x, s_i) - z_i) / sigma_i)^2) + 1/2 |S (x - x0)|^2,   S^T S = P0^-1,
/// with alpha bounded, an optional robust loss rho, and the covariance of the solution from
/// ceres::Covariance (falling back to the regularised inverse of J^T J when that fails).
///
/// Measurements may arrive in any order and more than once: each (vehicle, seq) counts once, and
/// Solve() sorts by (vehicle, seq), so the result does not depend on arrival order (bit for bit).
/// This is how late and backfilled data are absorbed. No DDS, no I/O; Solve() never throws.
///
/// Bounded for hours (docs/estimation.md, "Summarised past"): beyond `summarize_above`
/// measurements the emitter is static, so the past is summarised exactly where it can be. The
/// measurements are kept as cells of a grid over the receiver position, each the weighted sums of
/// its measurements (weight, position, value, value squared): sum_i w_i (h(s_i) - z_i)^2 =
/// W (h(s_bar) - z_bar)^2 + (sum_i w_i z_i^2 - W z_bar^2), exact but for h's curvature across a
/// cell. The grid doubles its cell size when it holds more than `max_summary_cells` cells, so a
/// solve costs at most that many residuals and memory stays flat whatever the mission length. The
/// state is a function of the set of measurements (the switch depends on their number, the cell
/// size on the cells they occupy), so the estimate still does not depend on arrival order (to
/// the rounding of the sums, ~1e-12 m). Once summarised, duplicates are the caller's to drop
/// (fusion's per-vehicle sequence set does): the smoother no longer keeps per-measurement keys.

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "common/estimation/batch_cost.h"
#include "common/estimation/estimator.h"

namespace meshsense::estimation {

/// How the measurements are given to Ceres (batch_cost.h); the same problem and solution.
enum class BatchShape {
  kCompressed,      ///< one block, 5 residuals in square-root-information form (default)
  kDenseBlock,      ///< one block of n residuals
  kPerMeasurement,  ///< n blocks of one residual (ceres::HuberLoss/CauchyLoss for a robust loss)
};

struct BatchOptions {
  Mat4 p0 = RssiTuning::Thesis().p0;  ///< prior covariance (square-root-information residual)
  bool use_prior = true;
  double r_db2 = 9.0;      ///< default measurement variance [dB^2]
  double alpha_min = 1.0;  ///< bounds on the path-loss exponent
  double alpha_max = 8.0;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 2.0;  ///< robust loss scale [sigmas]
  BatchShape shape = BatchShape::kCompressed;
  int max_iterations = 50;
  double function_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  /// Ends every solve at the minimum itself, not where a run from this start stopped: a last run
  /// on one residual per measurement and Gauss-Newton steps to the gradient's zero, so the same
  /// measurements give the same estimate (measured 1e-13 m) whatever solves came before (a
  /// replayed recording, a restarted fusion). Near the minimum it takes 2-5 iterations.
  bool polish = true;
  bool compute_covariance = true;
  /// Global search against wrong local minima (an RSSI fit far from the truth can sit on the wrong
  /// side of a range ring): on a hexagonal grid of positions around the sensors, kappa and alpha
  /// are solved in closed form (the model is linear in them) and Levenberg-Marquardt is also
  /// started from the best separated grid minima; the lowest cost wins. It runs on the first
  /// Solve(), when the measurement count has doubled since the last search, and when the fit is
  /// poor (2 cost / n > misfit_threshold).
  bool global_search = true;
  double search_radius_m = 800.0;  ///< around the centroid of the sensor positions
  double search_spacing_m = 50.0;
  int search_starts = 3;
  int search_max_measurements = 300;  ///< evenly spaced subsample for the grid
  double misfit_threshold = 2.0;
  /// Summarised past: measurements kept one by one up to this many (0: always one by one).
  int summarize_above = 4000;
  double summary_cell_m = 1.0;   ///< smallest cell of the receiver-position grid [m]
  int max_summary_cells = 4000;  ///< cells before the grid's cell size doubles
};

struct BatchSummary {
  /// kOk; kNoConvergence (iteration limit, estimate usable); kRankDeficient (estimate fine,
  /// covariance from the fallback); kNotInitialized (nothing to solve); kNumericalFailure (the
  /// solver's result was unusable: mean and covariance are the previous solution's).
  Status status = Status::kNotInitialized;
  Vec4 mean = Vec4::Zero();
  Mat4 covariance = Mat4::Zero();
  bool covariance_valid = false;
  bool covariance_fallback = false;
  int measurements = 0;
  int residuals = 0;  ///< measurements or, once summarised, grid cells in the solve
  int iterations = 0;
  bool searched = false;  ///< the global search ran in this Solve()
  int starts = 1;         ///< Levenberg-Marquardt runs
  double initial_cost = 0;
  double final_cost = 0;
  std::string message;  ///< Ceres's termination message
};

class BatchSmoother {
 public:
  enum class AddResult { kAdded, kDuplicate, kInvalid };

  explicit BatchSmoother(const BatchOptions& options = {});
  ~BatchSmoother();
  BatchSmoother(const BatchSmoother&) = delete;
  BatchSmoother& operator=(const BatchSmoother&) = delete;

  /// Adds one measurement: kAdded if (vehicle, seq) is new and the values are valid, kDuplicate if
  /// that key was seen before (the new copy is dropped; only while not summarised), kInvalid for
  /// NaN/inf/out-of-range values.
  AddResult Add(const RssiMeasurement& m);
  /// Whether (vehicle, seq) was added; once summarised, false for the summarised ones.
  bool Contains(uint32_t vehicle, uint64_t seq) const;

  /// Prior mean x0 (and covariance; the options' P0 if omitted). kInvalidInput if not valid.
  Status SetPrior(const Vec4& mean);
  Status SetPrior(const Vec4& mean, const Mat4& cov);
  /// Where the next Solve() starts. Default: the previous solution, else the prior mean.
  Status SetInitialGuess(const Vec4& x);

  BatchSummary Solve();

  const BatchSummary& last() const { return last_; }
  /// Measurements held (one by one or summarised).
  size_t size() const { return count_; }
  bool summarized() const { return summarized_; }
  /// Grid cells of the summary (0 while not summarised) and their size [m].
  size_t cells() const { return cells_.size(); }
  double cell_size_m() const { return cell_m_; }
  int64_t duplicates() const { return duplicates_; }
  int64_t invalid() const { return invalid_; }
  const BatchOptions& options() const { return options_; }
  /// Forgets all measurements (keeps the prior).
  void Clear();

 private:
  struct Key {
    uint32_t vehicle;
    uint64_t seq;
    bool operator==(const Key& o) const { return vehicle == o.vehicle && seq == o.seq; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const;
  };
  struct Cell {
    int64_t ix, iy, iz;
    bool operator==(const Cell& o) const { return ix == o.ix && iy == o.iy && iz == o.iz; }
  };
  struct CellHash {
    size_t operator()(const Cell& c) const;
  };
  struct Sums {  // weighted by w = 1 / r
    double w = 0, wx = 0, wy = 0, wz = 0, wv = 0, wvv = 0;
  };
  Cell CellOf(const Vec3& p) const;
  void AddToSummary(const RssiMeasurement& m);
  void Summarize();  // moves the measurements into the grid
  void Coarsen();    // doubles the cell size
  double MeasurementWeight(const RssiMeasurement& m) const;
  void PrepareArrays();
  /// Best separated grid minima (profile cost over kappa, alpha), at most `starts`.
  std::vector<Vec4> GridStarts(int starts) const;
  bool ComputeCovariance(const Vec4& x, const Mat4& data_info, const Mat4& prior_sqrt_info,
                         Mat4* cov, bool* fallback) const;
  Mat4 InformationMatrix(const Vec4& x) const;

  BatchOptions options_;
  std::vector<RssiMeasurement> meas_;
  std::unordered_set<Key, KeyHash> keys_;
  size_t count_ = 0;
  bool summarized_ = false;
  double cell_m_ = 0;
  std::unordered_map<Cell, Sums, CellHash> cells_;
  double scatter_ = 0;  // 1/2 sum over cells of (sum w v^2 - W v_bar^2): the cost the cells omit
  bool sorted_ = true;
  bool arrays_valid_ = false;
  // Structure-of-arrays copy of the sorted measurements for the cost function.
  std::vector<double> sx_, sy_, sz_, z_, w_;
  Vec4 prior_mean_ = Vec4(0, 0, models::kKappaTruth, models::kAlphaTruth);
  Mat4 prior_cov_;
  bool has_prior_mean_ = false;
  Vec4 guess_ = Vec4::Zero();
  bool has_guess_ = false;
  size_t searched_n_ = 0;
  BatchSummary last_;
  int64_t duplicates_ = 0;
  int64_t invalid_ = 0;
};

}  // namespace meshsense::estimation
