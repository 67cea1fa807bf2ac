#include "mission_internal.h"

namespace meshsense::mission {

void Mission::WriteReport(const std::string& outcome) {
  ReportInput in;
  in.scenario = &scenario_;
  in.mesh = f_.mesh;
  in.start_ns = start_ns_;
  in.duration_s = duration_s_;
  in.truth = obs_->Truth();
  in.estimates = obs_->Estimates();
  in.links = obs_->Links();
  in.plans = obs_->Plans();
  in.health = obs_->Health();
  in.deliveries = obs_->Deliveries();
  in.processes = sup_->started();
  in.restarts = sup_->restarts();
  in.drops = drops_log_;
  in.counters = counters_log_;
  in.outcome = outcome;
  in.total = [this](uint32_t n, const std::string& svc, const std::string& c) {
    return obs_->CounterTotal(n, svc, c);
  };
  for (const auto& f : fault_log_)
    if (f.value("fault", "") == "partition" || f.value("fault", "") == "disconnect")
      in.partitions.emplace_back(f["t"].get<double>(),
                                 f["t"].get<double>() + f["duration_s"].get<double>());
  json report = BuildReport(in);
  report["startup"] = startup_;
  if (f_.record) {
    std::error_code ec;
    const auto bytes = fs::file_size(out_ + "/mission.mcap", ec);
    report["recording"] = "mission.mcap";  // docs/operations.md: replay it with meshsense-replay
    report["recording_bytes"] = ec ? 0 : bytes;
  }
  std::ofstream(out_ + "/report.json") << report.dump(2) << "\n";
  std::ofstream(out_ + "/timeseries.json") << BuildTimeSeries(in).dump() << "\n";
  if (f_.soak) {
    // Warm-up: the first minute, or the first fifth of a long soak (pools, discovery, the batch
    // smoothers reaching their summarised size, docs/estimation.md).
    const int64_t warmup_ns =
        std::max<int64_t>(60'000'000'000LL, static_cast<int64_t>(duration_s_ * 0.2e9));
    json soak =
        BuildSoakReport(in, faults_injected_, fault_log_, obs_->Memory(start_ns_ + warmup_ns),
                        obs_->SolveTimes(), start_ns_ + warmup_ns);
    json skipped = json::object();
    for (const auto& k : f_.faults)
      if (k == "discovery" && !servers_)
        skipped[k] = mesh_ ? "no Discovery Server to kill: mission.discovery is peers"
                           : "no Discovery Server to kill: --mesh ideal discovers on loopback";
      else if ((k == "partition" || k == "disconnect") && !mesh_)
        skipped[k] = "no emulated mesh (--mesh ideal)";
    soak["faults_not_applicable"] = skipped;
    // Recovery (docs/mission.md, "Soak"): a killed service's next instance reporting health; a
    // partitioned or disconnected aircraft's measurements reaching fusion again after its links are
    // back.
    int recovered = 0, unrecovered = 0;
    double worst = 0;
    for (const auto& f : fault_log_) {
      const std::string k = f.value("fault", "");
      if (k != "kill" && k != "partition" && k != "disconnect" && k != "discovery") continue;
      if (f.contains("recovered_s")) {
        ++recovered;
        worst = std::max(worst, f["recovered_s"].get<double>());
      } else {
        ++unrecovered;
      }
    }
    // The same kills as the ground station heard them (ground_watch.h): over the mesh, through
    // the mission's discovery, where the launcher's own observer has a perfect link to every node.
    int heard = 0, unheard = 0;
    double heard_worst = 0;
    for (const auto& f : fault_log_) {
      if (f.value("fault", "") != "kill" || !ground_) continue;
      if (f.contains("heard_at_ground_s")) {
        ++heard;
        heard_worst = std::max(heard_worst, f["heard_at_ground_s"].get<double>());
      } else {
        ++unheard;
      }
    }
    if (ground_) {
      soak["kills_heard_at_ground"] = heard;
      soak["kills_unheard_at_ground"] = unheard;
      soak["heard_at_ground_s_max"] = heard_worst;
    }
    soak["faults_recovered"] = recovered;
    soak["faults_unrecovered"] = unrecovered;
    soak["recovery_s_max"] = worst;
    std::ofstream(out_ + "/soak.json") << soak.dump(2) << "\n";
  }
  // Debian's interpreter, which sees Debian's matplotlib (a pyenv or venv python3 on PATH may not).
  const std::string py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const auto r = netns::RunCommand({py, PlotScript(), out_});
  if (r.exit_code != 0) spdlog::warn("pictures failed: {}", r.output);
}

}  // namespace meshsense::mission
