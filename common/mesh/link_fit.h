#pragma once
/// Online fit of the packet-erasure link model beta(d) = clamp(0.5 erfc((d - c) / w) - o, 0, 1)
/// (thesis eq. 2.13) to (distance, delivered) observations of heartbeats, with the thesis's fit as
/// a Gaussian prior so that few observations stay near it and many move it. Maximum a posteriori
/// over the Bernoulli likelihood, binned by distance; solved with Ceres's gradient-problem solver.

#include <array>
#include <cstdint>
#include <string>

#include "common/models/link.h"

namespace meshsense::mesh {

/// Delivered / sent counts per distance bin.
class LinkObservations {
 public:
  static constexpr double kBinM = 10.0;
  static constexpr int kBins = 250;  ///< 0..2500 m; farther observations land in the last bin

  void Add(double distance_m, bool delivered);
  void AddCounts(double distance_m, uint64_t delivered, uint64_t sent);
  uint64_t total() const { return total_; }
  uint64_t delivered() const { return delivered_; }
  double sent(int bin) const { return sent_[bin]; }
  double got(int bin) const { return got_[bin]; }
  static double BinCenter(int bin) { return (bin + 0.5) * kBinM; }
  void Clear();

 private:
  std::array<double, kBins> sent_{};
  std::array<double, kBins> got_{};
  uint64_t total_ = 0, delivered_ = 0;
};

struct LinkPrior {
  models::LinkModel mean = models::LinkModel::Thesis();
  double center_sd_m = 150.0;
  double log_width_sd = 0.5;
  double offset_sd = 0.05;
};

struct LinkFit {
  bool ok = false;
  std::string message;
  models::LinkModel model;  ///< the prior's mean when !ok
  uint64_t observations = 0;
  double rmse = 0;            ///< RMS of (observed ratio - beta) per bin, weighted by counts
  double log_likelihood = 0;  ///< Bernoulli log-likelihood per observation at the fit
  int iterations = 0;
};

/// MAP fit; needs at least `min_observations` observations (else returns the prior, ok = false).
LinkFit FitLinkModel(const LinkObservations& obs, const LinkPrior& prior = {},
                     uint64_t min_observations = 50);

}  // namespace meshsense::mesh
