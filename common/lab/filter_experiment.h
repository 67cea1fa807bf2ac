#pragma once
/// The filter comparison of thesis ch. 5.2 on simulated flights (used by `meshsense-lab filters`
/// and by the statistical tests): one aircraft at 100 m AGL and 18 m/s flies an irregular
/// waypoint pattern around one emitter; beacons at 5 Hz with Gaussian RSSI noise. The initial
/// estimate is drawn uniformly in the listening disc around the aircraft at the first received
/// beacon (thesis ch. 5.1), kappa and alpha from the prior N(truth, P0) so that P0 is an honest
/// prior for them. Filters:
///   ekf         the thesis EKF (Joseph form), thesis tuning, started at the initial estimate
///   ukf_thesis  the thesis UKF: preset weights (Wm0 = -1/3), thesis tuning, initial estimate
///   ukf_single  a single UKF with our default weights and tuning, initial estimate (ablation)
///   ukf         our default: Gaussian-sum UKF tiling the listening disc (with init_error_m >= 0:
///               splitting N(initial estimate, P0) instead), default tuning
///   ukf2        the same with kappa and alpha fixed (thesis Table 5.1's 2-state filter)
///   pf          the thesis particle filter (disc initialisation), thesis tuning
///   batch       the Ceres smoother over all measurements so far, prior N(initial estimate, P0),
///               re-solved every batch_every_s with a warm start
/// Deterministic for a seed.

#include <cstdint>
#include <string>
#include <vector>

#include "common/estimation/batch.h"
#include "common/estimation/estimator.h"
#include "common/estimation/gaussian_sum.h"
#include "common/estimation/pf.h"
#include "common/estimation/simulate.h"
#include "common/estimation/unscented.h"

namespace meshsense::estimation {

struct FilterExperimentConfig {
  double duration_s = 300.0;
  double sigma_db = models::kSigmaDb;      ///< truth noise (the filters use R of their tuning)
  double kappa_dbm = models::kKappaTruth;  ///< truth
  double alpha = models::kAlphaTruth;      ///< truth
  double listen_radius_m = 800.0;
  /// < 0: the thesis's initialisation (uniform in the listening disc around the aircraft);
  /// >= 0: the truth plus an error of this size [m] in a random direction.
  double init_error_m = -1.0;
  bool radio_from_prior = true;  ///< initial kappa, alpha ~ N(truth, P0); false: the truth
  bool quantize = false;         ///< RSSI rounded to the receiver byte
  double beacon_hz = 5.0;
  double start_min_m = 200.0;  ///< aircraft start: this far from the emitter, random heading
  double start_max_m = 600.0;
  WaypointOptions pattern;                            ///< centred on the emitter
  RssiTuning thesis_tuning = RssiTuning::Thesis();    ///< ekf, ukf_thesis, pf, batch prior
  RssiTuning default_tuning = RssiTuning::Default();  ///< ukf, ukf2, ukf_single
  UkfParams ukf = UkfParams::Default();
  UkfParams ukf_thesis = UkfParams::Thesis();
  GaussianSumOptions gaussian_sum;
  PfOptions pf;
  double batch_every_s = 1.0;  ///< the batch is re-solved (warm start) this often
  /// The batch smoother's summarised past (BatchOptions): kept one by one up to this many, then
  /// in at most batch_max_cells grid cells.
  int batch_summarize_above = BatchOptions{}.summarize_above;
  int batch_max_cells = BatchOptions{}.max_summary_cells;
  bool run_pf = true;
  bool run_batch = true;
};

/// One filter's numbers in one run. Errors are horizontal position errors [m].
struct FilterRunMetrics {
  std::string name;
  double rms_m = 0;             ///< RMS over the flight (every update; the batch at its solves)
  double final_m = 0;           ///< at the end of the flight
  double final_nees = 0;        ///< position NEES at the end
  double mean_nees = 0;         ///< position NEES averaged over the flight
  int64_t failed = 0;           ///< updates (or solves) that returned an error
  double final_components = 0;  ///< Gaussian-sum filters: components at the end (else 0)
  double mean_components = 0;   ///< Gaussian-sum filters: components per update, averaged
};

struct FilterRunResult {
  std::vector<FilterRunMetrics> filters;  ///< in the order listed above
  double crlb_final_m = 0;  ///< sqrt(trace([J^-1]_pos)) over the whole flight, at the truth
  int measurements = 0;
  double initial_error_m = 0;
};

/// Runs one Monte Carlo run of the comparison.
FilterRunResult RunFilterExperiment(const FilterExperimentConfig& c, uint64_t seed);

}  // namespace meshsense::estimation
