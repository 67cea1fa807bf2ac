#pragma once
// The mission report (docs/contracts.md's report.json and soak.json keys) and the time series the
// pictures are drawn from, computed from what the launcher observed.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "observer.h"
#include "services/sim/scenario.h"

namespace meshsense::mission {

struct ReportInput {
  const sim::Scenario* scenario = nullptr;
  std::string mesh;
  int64_t start_ns = 0;
  double duration_s = 0;  ///< of flight (sim seconds)
  std::map<uint32_t, std::vector<TruthSample>> truth;
  std::map<uint32_t, std::vector<EstimateSample>> estimates;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<LinkSample>> links;
  std::map<uint32_t, std::vector<PlanSample>> plans;
  std::map<std::pair<uint32_t, std::string>, std::map<std::string, uint64_t>> health;
  std::map<uint32_t, DeliverySample> deliveries;
  std::function<uint64_t(uint32_t, const std::string&, const std::string&)>
      total;  ///< CounterTotal
  int processes = 0;
  int restarts = 0;
  std::vector<nlohmann::json>
      drops;  ///< mesh updates: {t, beta, direct, hops, route, links, rx, e2e}
  std::vector<nlohmann::json> counters;               ///< {t, taken: {v: n}, live: {v: n}}
  std::vector<std::pair<double, double>> partitions;  ///< [start, end) in flight seconds
  std::string outcome;
};

/// What the fusion center knows at an emitter's first measurement: somewhere in the listening disc
/// of the aircraft that heard it (its Gaussian-sum UKF starts there), kappa and alpha with P0's
/// variances (docs/models.md eq. 5.2). The report's mutual information is 0.5 log det(this) /
/// det(P).
Eigen::Matrix4d PriorCovariance(double listen_radius_m);

nlohmann::json BuildReport(const ReportInput& in);
nlohmann::json BuildTimeSeries(const ReportInput& in);
nlohmann::json BuildSoakReport(
    const ReportInput& in, int faults_injected, const std::vector<nlohmann::json>& faults,
    const std::map<std::pair<uint32_t, std::string>, MemoryStats>& memory,
    const std::map<uint32_t, std::vector<std::pair<int64_t, uint64_t>>>& solve_us,
    int64_t warmup_end_ns);
/// The Python script that draws mission.png, errors.png and links.png from DIR/timeseries.json.
std::string PlotScript();

}  // namespace meshsense::mission
