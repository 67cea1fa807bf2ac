#include "common/lab/filter_experiment.h"

#include <cmath>
#include <memory>

#include "common/estimation/batch.h"
#include "common/estimation/consistency.h"
#include "common/estimation/ekf.h"
#include "common/estimation/gaussian_sum.h"
#include "common/estimation/ukf.h"

namespace meshsense::estimation {

namespace {
constexpr double kTwoPi = 6.283185307179586477;

struct Accumulator {
  double se = 0, nees = 0;
  int n = 0, nees_n = 0;
  void Add(const Vec4& est, const Mat4& cov, const Vec4& truth) {
    se += (est - truth).head<2>().squaredNorm();
    ++n;
    const double v = PositionNees(est, cov, truth);
    if (std::isfinite(v)) {
      nees += v;
      ++nees_n;
    }
  }
};

FilterRunMetrics Finish(const std::string& name, const Accumulator& a, const Vec4& est,
                        const Mat4& cov, const Vec4& truth, int64_t failed) {
  FilterRunMetrics m;
  m.name = name;
  m.rms_m = a.n > 0 ? std::sqrt(a.se / a.n) : 0;
  m.final_m = (est - truth).head<2>().norm();
  m.final_nees = PositionNees(est, cov, truth);
  m.mean_nees = a.nees_n > 0 ? a.nees / a.nees_n : 0;
  m.failed = failed;
  return m;
}
}  // namespace

FilterRunResult RunFilterExperiment(const FilterExperimentConfig& c, uint64_t seed) {
  Rng rng(seed);
  Rng pf_rng(DeriveSeed(seed, 0x9F));  // the particle filter's own stream
  const Vec4 truth(0.0, 0.0, c.kappa_dbm, c.alpha);

  // Flight and beacons.
  const double r0 =
      std::sqrt(rng.Uniform(c.start_min_m * c.start_min_m, c.start_max_m * c.start_max_m));
  const double th0 = rng.Uniform(0, kTwoPi);
  const models::Pose2 start{r0 * std::cos(th0), r0 * std::sin(th0), rng.Uniform(0, kTwoPi)};
  WaypointOptions wo = c.pattern;
  wo.center = truth.head<2>();
  const Trajectory tr = WaypointPattern(wo, start, c.duration_s, 0.2, rng);
  BeaconOptions bo;
  bo.rate_hz = c.beacon_hz;
  bo.sigma_db = c.sigma_db;
  bo.quantize = c.quantize;
  bo.listen_radius_m = c.listen_radius_m;
  const std::vector<RssiMeasurement> ms = SimulateBeacons(tr, truth, bo, rng);

  FilterRunResult out;
  out.measurements = static_cast<int>(ms.size());
  if (ms.empty()) return out;

  // Initial estimate.
  const RssiTuning& t = c.thesis_tuning;
  const RssiTuning& td = c.default_tuning;
  Vec4 x0;
  if (c.init_error_m < 0) {
    const double r = c.listen_radius_m * std::sqrt(rng.Uniform());
    const double th = rng.Uniform(0, kTwoPi);
    x0.head<2>() = ms.front().sensor.head<2>() + r * Eigen::Vector2d(std::cos(th), std::sin(th));
  } else {
    const double th = rng.Uniform(0, kTwoPi);
    x0.head<2>() = truth.head<2>() + c.init_error_m * Eigen::Vector2d(std::cos(th), std::sin(th));
  }
  x0[2] = truth[2];
  x0[3] = truth[3];
  if (c.radio_from_prior) {
    x0[2] += std::sqrt(t.p0(2, 2)) * rng.Normal();
    x0[3] += std::sqrt(t.p0(3, 3)) * rng.Normal();
  }
  out.initial_error_m = (x0 - truth).head<2>().norm();

  RssiEkf ekf(t);
  RssiUkf ukf_thesis(t, c.ukf_thesis);
  RssiUkf ukf_single(td, c.ukf);
  GaussianSumOptions go = c.gaussian_sum;
  go.listen_radius_m = c.listen_radius_m;
  go.fix_radio = false;
  RssiGaussianSumUkf ukf(td, c.ukf, go);
  go.fix_radio = true;
  RssiGaussianSumUkf ukf2(td, c.ukf, go);
  PfOptions po = c.pf;
  po.seed = pf_rng.Next();
  po.listen_radius_m = c.listen_radius_m;
  RssiParticleFilter pf(t, po);

  const Eigen::Vector2d radio_mean = x0.tail<2>();
  const Eigen::Matrix2d radio_cov = t.p0.bottomRightCorner<2, 2>();
  ekf.Reset(x0, t.p0);
  ukf_thesis.Reset(x0, t.p0);
  ukf_single.Reset(x0, td.p0);
  if (c.init_error_m < 0) {
    // Thesis initialisation: the initial estimate carries no information beyond "within the
    // listening radius", which is what the disc says.
    ukf.InitializeDisc(ms.front().sensor, radio_mean, radio_cov);
    ukf2.InitializeDisc(ms.front().sensor, radio_mean, radio_cov);
  } else {
    // A given initial error: N(x0, P0) is then a fair prior.
    ukf.InitializeGaussian(x0, td.p0);
    ukf2.InitializeGaussian(x0, td.p0);
  }
  std::vector<RssiEstimator*> filters = {&ekf, &ukf_thesis, &ukf_single, &ukf, &ukf2};
  std::vector<std::string> names = {"ekf", "ukf_thesis", "ukf_single", "ukf", "ukf2"};
  if (c.run_pf) {
    pf.InitializeDisc(ms.front().sensor, radio_mean, radio_cov);
    filters.push_back(&pf);
    names.push_back("pf");
  }
  const size_t nf = filters.size();

  BatchOptions bopt;
  bopt.p0 = t.p0;
  bopt.r_db2 = t.r_db2;
  bopt.search_radius_m = c.listen_radius_m;
  bopt.summarize_above = c.batch_summarize_above;
  bopt.max_summary_cells = c.batch_max_cells;
  BatchSmoother batch(bopt);
  batch.SetPrior(x0, t.p0);
  Vec4 batch_mean = x0;
  Mat4 batch_cov = t.p0;
  int64_t batch_failed = 0;

  std::vector<Accumulator> acc(nf);
  double ukf_components = 0, ukf2_components = 0;
  Accumulator bacc;
  double last_t = ms.front().stamp_ns * 1e-9;
  double next_batch = last_t + c.batch_every_s;
  for (size_t k = 0; k < ms.size(); ++k) {
    const RssiMeasurement& m = ms[k];
    const double tk = m.stamp_ns * 1e-9;
    const double dt = tk - last_t;
    last_t = tk;
    for (size_t i = 0; i < nf; ++i) {
      if (k > 0) filters[i]->Predict(dt);
      filters[i]->Update(m);
      acc[i].Add(filters[i]->mean(), filters[i]->covariance(), truth);
    }
    ukf_components += ukf.components();
    ukf2_components += ukf2.components();
    if (c.run_batch) {
      batch.Add(m);
      if (tk >= next_batch - 1e-9 || k + 1 == ms.size()) {
        next_batch += c.batch_every_s;
        const BatchSummary s = batch.Solve();
        if (s.status == Status::kOk || s.status == Status::kNoConvergence ||
            s.status == Status::kRankDeficient) {
          batch_mean = s.mean;
          if (s.covariance_valid) batch_cov = s.covariance;
        } else {
          ++batch_failed;
        }
        bacc.Add(batch_mean, batch_cov, truth);
      }
    }
  }
  for (size_t i = 0; i < nf; ++i) {
    out.filters.push_back(Finish(names[i], acc[i], filters[i]->mean(), filters[i]->covariance(),
                                 truth, filters[i]->rejected()));
  }
  if (c.run_batch) {
    out.filters.push_back(Finish("batch", bacc, batch_mean, batch_cov, truth, batch_failed));
  }
  for (auto& m : out.filters) {
    if (m.name == "ukf") {
      m.final_components = ukf.components();
      m.mean_components = ukf_components / ms.size();
    } else if (m.name == "ukf2") {
      m.final_components = ukf2.components();
      m.mean_components = ukf2_components / ms.size();
    }
  }

  std::vector<Vec3> sensors;
  sensors.reserve(ms.size());
  for (const auto& m : ms) sensors.push_back(m.sensor);
  out.crlb_final_m = CrlbPositionRmse(RssiInformation(sensors, truth, c.sigma_db, &t.p0));
  return out;
}

}  // namespace meshsense::estimation
