#pragma once
/// Gaussian-sum UKF for one RSSI emitter: a weighted bank of sigma-point UKFs (unscented.h), the
/// default sequential filter of meshsense. A single Gaussian cannot represent what one aircraft
/// knows early on (the emitter is somewhere in the listening disc, then on a ring of the measured
/// range), and a UKF started far outside its P0 locks onto a wrong point with a small covariance
/// (see docs/estimation.md). Like the thesis's particle filter, InitializeDisc tiles the listening
/// disc around the aircraft, here with Gaussian components on a hexagonal grid; each measurement
/// updates every component and multiplies its weight by the predictive likelihood
/// N(z; zbar_k, Pzz_k); components far below the best are pruned and close ones merged (moment
/// matching), so after the ambiguity resolves a single UKF remains and the cost is one UKF update.
/// mean() and covariance() are the moments of the mixture. With fix_radio, kappa and alpha are held
/// at their initial values (the 2-state filter of thesis Table 5.1).
///
/// Buffers are reserved at construction (max_components); updates do not allocate. A failed
/// update (every component failed) returns kNumericalFailure and leaves the mixture unchanged.

#include <cmath>
#include <vector>

#include "common/estimation/estimator.h"
#include "common/estimation/unscented.h"

namespace meshsense::estimation {

struct GaussianSumOptions {
  double listen_radius_m = 800.0;
  double spacing_m = 100.0;      ///< hexagonal grid spacing of the initial components
  double sigma_fraction = 0.45;  ///< component position std = sigma_fraction * spacing
  int max_components = 256;
  double prune_log_ratio = 23.0;     ///< drop components with log w < log w_max - this (1e-10)
  double merge_mahalanobis2 = 0.25;  ///< merge when d^T (P_i + P_j)^-1 d < this (position block)
  /// A component lighter than absorb_weight_ratio times a heavier one within absorb_mahalanobis2
  /// of it is absorbed too (it no longer changes the moments, only the cost).
  double absorb_weight_ratio = 1e-3;
  double absorb_mahalanobis2 = 9.0;
  int merge_every = 5;     ///< updates between merge passes
  bool fix_radio = false;  ///< 2-state variant: kappa and alpha not estimated
};

class RssiGaussianSumUkf final : public RssiEstimator {
 public:
  RssiGaussianSumUkf(const RssiTuning& tuning = RssiTuning::Thesis(),
                     const UkfParams& params = UkfParams::Default(),
                     const GaussianSumOptions& options = {});

  const char* name() const override { return options_.fix_radio ? "gs-ukf2" : "gs-ukf"; }
  Vec4 mean() const override { return mean_; }
  Mat4 covariance() const override { return cov_; }

  /// Where the team was told to look: an isotropic Gaussian over the emitter's (x, y).
  struct Area {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double sigma_m = 0;
  };

  /// Components on a hexagonal grid over the disc of options.listen_radius_m around the sensor's
  /// (x, y); kappa and alpha from N(radio_mean, radio_cov) (their mean and covariance, shared by
  /// all components). Equal weights, or with `area` each component weighted by the area's density
  /// at its centre (the disc times the search prior, docs/estimation.md "Search areas").
  Status InitializeDisc(const Vec3& sensor, const Eigen::Vector2d& radio_mean,
                        const Eigen::Matrix2d& radio_cov, const Area* area = nullptr);

  /// A trusted Gaussian prior N(mean, cov), split into components where its position spread is
  /// wider than one component (hexagonal grid out to 3.5 sigma of N(mean, cov - S), S the component
  /// covariance, weights from that density); a single component (a plain UKF) when it is not.
  Status InitializeGaussian(const Vec4& mean, const Mat4& cov);

  int components() const { return static_cast<int>(comp_.size()); }
  /// Component i: weight, mean, covariance (for inspection and plots).
  double component_weight(int i) const { return std::exp(comp_[i].logw); }
  const Vec4& component_mean(int i) const { return comp_[i].x; }
  const Mat4& component_covariance(int i) const { return comp_[i].p; }
  const GaussianSumOptions& options() const { return options_; }

 protected:
  /// A single component: a plain UKF.
  Status DoReset(const Vec4& mean, const Mat4& cov) override;
  Status DoPredict(double dt_s) override;
  Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) override;

 private:
  struct Component {
    Vec4 x;
    Mat4 p;
    double logw;
  };
  Status UpdateComponent(const Component& in, double z, const Vec3& s, double r,
                         Component* out) const;
  void Normalize(std::vector<Component>* c) const;
  void Merge();
  void ComputeMoments();
  /// Hexagonal grid of unit spacing scaled by `spacing`, points within `radius`; the spacing grows
  /// until at most max_components points fit. Returns the spacing used.
  double HexGrid(double spacing, double radius, std::vector<Eigen::Vector2d>* out) const;

  UkfParams params_;
  UnscentedWeights w4_, w2_;
  bool weights_ok_;
  GaussianSumOptions options_;
  std::vector<Component> comp_, next_;
  int since_merge_ = 0;
  Vec4 mean_ = Vec4::Zero();
  Mat4 cov_ = Mat4::Identity();
};

}  // namespace meshsense::estimation
