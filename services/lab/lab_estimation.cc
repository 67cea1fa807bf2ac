// Chapter 5 experiments (issue 3): `filters`, the EKF / UKF / 2-state UKF / particle filter /
// batch comparison on simulated flights (common/lab/filter_experiment.h).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fstream>

#include "common/estimation/batch.h"
#include "common/estimation/consistency.h"
#include "common/estimation/random.h"
#include "common/lab/filter_experiment.h"
#include "lab.h"

namespace meshsense::lab {

namespace {

using estimation::FilterExperimentConfig;
using estimation::FilterRunResult;

struct Aggregate {
  std::vector<double> rms, final_err, final_nees, mean_nees, final_components, mean_components;
  int single_at_end = 0;
  int64_t failed = 0;
};

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}
double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}
double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct FiltersFlags {
  int first_run = 0;  ///< run indices first_run .. first_run + runs - 1 (held-out tuning sets)
};

nlohmann::json RunFilters(const FilterExperimentConfig& cfg, const FiltersFlags& ff,
                          const CommonFlags& flags) {
  const std::vector<std::string> names = {"ekf",  "ukf_thesis", "ukf_single", "ukf",
                                          "ukf2", "pf",         "batch"};
  std::vector<Aggregate> agg(names.size());
  std::vector<double> crlb2, init_err;
  int64_t measurements = 0;
  for (int run = 0; run < flags.runs; ++run) {
    const FilterRunResult r = estimation::RunFilterExperiment(
        cfg, estimation::DeriveSeed(flags.seed, ff.first_run + run));
    for (const auto& m : r.filters) {
      const size_t i = std::find(names.begin(), names.end(), m.name) - names.begin();
      if (i >= names.size()) continue;
      agg[i].rms.push_back(m.rms_m);
      agg[i].final_err.push_back(m.final_m);
      agg[i].final_nees.push_back(m.final_nees);
      agg[i].mean_nees.push_back(m.mean_nees);
      agg[i].failed += m.failed;
      agg[i].final_components.push_back(m.final_components);
      agg[i].mean_components.push_back(m.mean_components);
      if (m.final_components == 1) ++agg[i].single_at_end;
    }
    crlb2.push_back(r.crlb_final_m * r.crlb_final_m);
    init_err.push_back(r.initial_error_m);
    measurements += r.measurements;
    if ((run + 1) % 10 == 0 || run + 1 == flags.runs) {
      Progress("filters", std::to_string(run + 1) + "/" + std::to_string(flags.runs) + " runs");
    }
  }
  nlohmann::json filters = nlohmann::json::object();
  for (size_t i = 0; i < names.size(); ++i) {
    const Aggregate& a = agg[i];
    if (a.rms.empty()) continue;
    filters[names[i]] = {
        {"rms_m", Mean(a.rms)},         // per-run RMS over the flight, averaged
        {"final_m", Rms(a.final_err)},  // RMS over runs of the final error
        {"final_mean_m", Mean(a.final_err)},
        {"final_median_m", Median(a.final_err)},
        {"anees", Mean(a.final_nees)},        // mean over runs of the final position NEES
        {"anees_flight", Mean(a.mean_nees)},  // NEES averaged over the flight, then runs
        {"failed_updates", a.failed},
    };
    if (Mean(a.final_components) > 0) {  // Gaussian-sum filters
      filters[names[i]]["components_final_mean"] = Mean(a.final_components);
      filters[names[i]]["components_flight_mean"] = Mean(a.mean_components);
      filters[names[i]]["runs_ending_with_one_component"] = a.single_at_end;
    }
  }
  const estimation::Interval iv = estimation::AneesInterval(flags.runs);
  nlohmann::json out = {
      {"runs", flags.runs},
      {"seed", flags.seed},
      {"first_run", ff.first_run},
      {"filters", filters},
      {"crlb_final_m", std::sqrt(Mean(crlb2))},
      {"anees_interval_95", {iv.lo, iv.hi}},
      {"initial_error_mean_m", Mean(init_err)},
      {"measurements_per_run", flags.runs > 0 ? static_cast<double>(measurements) / flags.runs : 0},
      {"config",
       {{"duration_s", cfg.duration_s},
        {"sigma_db", cfg.sigma_db},
        {"kappa_dbm", cfg.kappa_dbm},
        {"alpha", cfg.alpha},
        {"init_error_m", cfg.init_error_m},
        {"listen_radius_m", cfg.listen_radius_m},
        {"quantize", cfg.quantize},
        {"particles", cfg.pf.particles},
        {"r_db2", cfg.thesis_tuning.r_db2},
        {"q_thesis",
         {cfg.thesis_tuning.q(0, 0), cfg.thesis_tuning.q(1, 1), cfg.thesis_tuning.q(2, 2),
          cfg.thesis_tuning.q(3, 3)}},
        {"q_default",
         {cfg.default_tuning.q(0, 0), cfg.default_tuning.q(1, 1), cfg.default_tuning.q(2, 2),
          cfg.default_tuning.q(3, 3)}},
        {"gaussian_sum_spacing_m", cfg.gaussian_sum.spacing_m},
        {"q_pos_default", cfg.default_tuning.q(0, 0)},
        {"ukf", {cfg.ukf.alpha, cfg.ukf.beta, cfg.ukf.kappa}},
        {"ukf_thesis", {cfg.ukf_thesis.alpha, cfg.ukf_thesis.beta, cfg.ukf_thesis.kappa}}}},
  };
  return out;
}

struct BatchDataFlags {
  int measurements = 10000;
  std::string out;
};

// The data set of BM_BatchSmoother (estimation::BenchmarkMeasurements) as CSV for
// services/bench/batch_vs_scipy.py, and the Ceres solution from the benchmark's start point.
nlohmann::json RunBatchData(const BatchDataFlags& b, const CommonFlags& flags) {
  const auto ms = estimation::BenchmarkMeasurements(b.measurements, flags.seed);
  std::ofstream f(b.out);
  if (!f) throw std::runtime_error("cannot write " + b.out);
  f.precision(17);
  f << "vehicle,seq,stamp_ns,sx,sy,sz,rssi_dbm\n";
  for (const auto& m : ms) {
    f << m.vehicle << ',' << m.seq << ',' << m.stamp_ns << ',' << m.sensor[0] << ',' << m.sensor[1]
      << ',' << m.sensor[2] << ',' << m.rssi_dbm << '\n';
  }
  estimation::BatchOptions o;
  o.global_search = false;
  estimation::BatchSmoother s(o);
  for (const auto& m : ms) s.Add(m);
  estimation::Vec4 start = estimation::BenchmarkEmitter();
  start[0] += 100;
  start[1] += 100;
  s.SetPrior(start);
  s.SetInitialGuess(start);
  const estimation::BatchSummary r = s.Solve();
  const estimation::RssiTuning t = estimation::RssiTuning::Thesis();
  return {{"measurements", ms.size()},
          {"csv", b.out},
          {"truth",
           {estimation::BenchmarkEmitter()[0], estimation::BenchmarkEmitter()[1],
            estimation::BenchmarkEmitter()[2], estimation::BenchmarkEmitter()[3]}},
          {"start", {start[0], start[1], start[2], start[3]}},
          {"prior_diag", {t.p0(0, 0), t.p0(1, 1), t.p0(2, 2), t.p0(3, 3)}},
          {"r_db2", o.r_db2},
          {"ceres",
           {{"status", estimation::ToString(r.status)},
            {"x", {r.mean[0], r.mean[1], r.mean[2], r.mean[3]}},
            {"final_cost", r.final_cost},
            {"iterations", r.iterations}}}};
}

}  // namespace

void RegisterEstimationCommands(CLI::App& app) {
  auto cfg = std::make_shared<FilterExperimentConfig>();
  auto ff = std::make_shared<FiltersFlags>();
  CLI::App* cmd = AddCommand(
      app, "filters",
      "ch. 5: EKF, UKF (default and thesis preset), 2-state UKF, particle filter and Ceres batch "
      "on simulated flights (one aircraft, 100 m AGL, 18 m/s, waypoint pattern near one emitter)",
      50, [cfg, ff](const CommonFlags& flags) { return RunFilters(*cfg, *ff, flags); });
  cmd->add_option("--sigma", cfg->sigma_db, "true RSSI noise std [dB] (filters keep R = 9 dB^2)")
      ->check(CLI::Range(0.0, 30.0));
  cmd->add_option("--alpha", cfg->alpha, "true path-loss exponent")->check(CLI::Range(1.0, 8.0));
  cmd->add_option("--kappa", cfg->kappa_dbm, "true reference power [dBm]");
  cmd->add_option("--duration", cfg->duration_s, "flight duration [s]")
      ->check(CLI::Range(1.0, 36000.0));
  cmd->add_option("--init-error", cfg->init_error_m,
                  "initial position error [m] in a random direction; < 0: uniform in the "
                  "listening disc around the aircraft (thesis)");
  cmd->add_flag("--quantize", cfg->quantize, "round RSSI to the RFM22B receiver byte");
  cmd->add_option("--particles", cfg->pf.particles, "particle filter size")
      ->check(CLI::Range(10, 1000000));
  cmd->add_option("--ukf-alpha", cfg->ukf.alpha, "default UKF sigma-point alpha");
  cmd->add_option("--ukf-beta", cfg->ukf.beta, "default UKF beta");
  cmd->add_option("--ukf-kappa", cfg->ukf.kappa, "default UKF kappa");
  cmd->add_option_function<double>(
         "--q-pos",
         [cfg](double q) { cfg->default_tuning.q(0, 0) = cfg->default_tuning.q(1, 1) = q; },
         "position process noise of the default filters [m^2 per 0.2 s] (default 1e-4; "
         "thesis 1e-2)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--gs-spacing", cfg->gaussian_sum.spacing_m,
                  "Gaussian-sum UKF: grid spacing of the initial components [m]")
      ->check(CLI::Range(10.0, 10000.0));
  cmd->add_option("--batch-every", cfg->batch_every_s, "re-solve the batch every ... [s]")
      ->check(CLI::Range(0.2, 36000.0));
  cmd->add_option("--batch-summarize-above", cfg->batch_summarize_above,
                  "batch smoother: measurements kept one by one before the past is summarised "
                  "in grid cells (0: never)")
      ->check(CLI::Range(0, 100000000));
  cmd->add_option("--batch-max-cells", cfg->batch_max_cells,
                  "batch smoother: grid cells of the summarised past before the cells double")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--first-run", ff->first_run,
                  "index of the first run (runs first-run .. first-run + runs - 1 of the seed; "
                  "the defaults were tuned on runs 1000-1299 of seed 1)")
      ->check(CLI::Range(0, 1000000000));
  cmd->add_flag("!--no-pf", cfg->run_pf, "skip the particle filter");
  cmd->add_flag("!--no-batch", cfg->run_batch, "skip the batch smoother");

  auto bd = std::make_shared<BatchDataFlags>();
  CLI::App* data =
      AddCommand(app, "batch-data",
                 "write the batch-smoother benchmark data set (CSV) and its Ceres solution, for "
                 "services/bench/batch_vs_scipy.py",
                 1, [bd](const CommonFlags& flags) { return RunBatchData(*bd, flags); });
  data->add_option("--measurements", bd->measurements, "number of measurements")
      ->check(CLI::Range(1, 10000000));
  data->add_option("--out", bd->out, "CSV file to write")->required();
}

}  // namespace meshsense::lab
