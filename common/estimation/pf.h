#pragma once
/// Sampling-importance-resampling particle filter for one RSSI emitter (thesis Appendix A.2.3):
/// particles [x, y, kappa, alpha], initialised uniformly in a disc of the listening radius around
/// the aircraft (or from a Gaussian); random-walk time update with Q; Gaussian likelihood with
/// log-domain weights; systematic resampling when the effective sample size falls below
/// ess_fraction * N, followed by roughening (Gordon et al. 1993: jitter of std
/// K * spread_d * N^(-1/4) per dimension, as the state is static); kappa and alpha kept in bounds.
/// The estimate and covariance are the weighted particle mean and covariance. All buffers are
/// allocated at construction: updates do not allocate.

#include <Eigen/Core>

#include "common/estimation/estimator.h"
#include "common/estimation/random.h"

namespace meshsense::estimation {

struct PfOptions {
  int particles = 2000;
  double listen_radius_m = 800.0;
  double ess_fraction = 0.5;  ///< resample when ESS < ess_fraction * particles
  double roughening_k = 0.2;  ///< roughening constant K
  double kappa_min_dbm = -60.0;
  double kappa_max_dbm = 60.0;
  double alpha_min = 1.0;
  double alpha_max = 8.0;
  uint64_t seed = 1;
};

class RssiParticleFilter final : public RssiEstimator {
 public:
  explicit RssiParticleFilter(const RssiTuning& tuning = RssiTuning::Thesis(),
                              const PfOptions& options = {});

  const char* name() const override { return "pf"; }
  /// Weighted particle mean and covariance, computed on first use after a change.
  Vec4 mean() const override;
  Mat4 covariance() const override;

  /// Thesis initialisation: positions uniform in the disc of options.listen_radius_m around the
  /// sensor's (x, y); kappa and alpha drawn from N(radio_mean, radio_cov) within their bounds.
  Status InitializeDisc(const Vec3& sensor, const Eigen::Vector2d& radio_mean,
                        const Eigen::Matrix2d& radio_cov);

  const PfOptions& options() const { return options_; }
  int particles() const { return n_; }
  /// Effective sample size 1 / sum w_i^2 of the current (normalised) weights.
  double ess() const { return ess_; }
  int64_t resamples() const { return resamples_; }

 protected:
  /// Gaussian initialisation: particles drawn from N(mean, cov), bounds applied.
  Status DoReset(const Vec4& mean, const Mat4& cov) override;
  Status DoPredict(double dt_s) override;
  Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) override;

 private:
  void ApplyBounds();
  void Resample();
  void Roughen();
  void Invalidate() { mean_valid_ = cov_valid_ = false; }

  PfOptions options_;
  int n_;
  Rng rng_;
  // Particles, structure of arrays: x, y, kappa, alpha, log weight (normalised: logsumexp = 0).
  Eigen::ArrayXd px_, py_, pk_, pa_, lw_;
  Eigen::ArrayXd scratch_[5];
  Eigen::ArrayXf fscratch_;
  Eigen::ArrayXd w_;  ///< normalised weights exp(lw_), kept current by every change
  mutable Eigen::ArrayXd tmp_;
  mutable Vec4 mean_ = Vec4::Zero();
  mutable Mat4 cov_ = Mat4::Identity();
  mutable bool mean_valid_ = false, cov_valid_ = false;
  double ess_ = 0;
  int64_t resamples_ = 0;
};

}  // namespace meshsense::estimation
