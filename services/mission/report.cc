#include "report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "report_mesh.h"

namespace meshsense::mission {

using json = nlohmann::json;

namespace {

double Seconds(int64_t t_ns, int64_t start_ns) {
  return static_cast<double>(t_ns - start_ns) * 1e-9;
}

double PosError(const EstimateSample& s, const sim::EmitterSpec& e) {
  return std::hypot(s.mean[0] - e.x_m, s.mean[1] - e.y_m);
}

double PosNees(const EstimateSample& s, const sim::EmitterSpec& e) {
  const Eigen::Vector2d d(s.mean[0] - e.x_m, s.mean[1] - e.y_m);
  const Eigen::Matrix2d p = s.cov.topLeftCorner<2, 2>();
  Eigen::LDLT<Eigen::Matrix2d> ldlt(p);
  if (ldlt.info() != Eigen::Success || !(p.determinant() > 0)) return -1;
  return d.dot(ldlt.solve(d));
}

// 0.5 ln det(P0) / det(P): the information an estimate holds beyond the prior [nats].
double Information(const Eigen::Matrix4d& p, double listen_radius_m) {
  const double a = PriorCovariance(listen_radius_m).determinant(), b = p.determinant();
  if (!(a > 0) || !(b > 0)) return 0;
  return 0.5 * std::log(a / b);
}

bool InPartition(const ReportInput& in, double t) {
  for (const auto& [a, b] : in.partitions)
    if (t >= a && t < b + 10.0) return true;  // and 10 s to recover after it
  return false;
}

uint64_t Total(const ReportInput& in, uint32_t node, const std::string& svc,
               const std::string& name) {
  return in.total ? in.total(node, svc, name) : 0;
}

uint64_t Current(const ReportInput& in, uint32_t node, const std::string& svc,
                 const std::string& name) {
  auto it = in.health.find({node, svc});
  if (it == in.health.end()) return 0;
  auto c = it->second.find(name);
  return c == it->second.end() ? 0 : c->second;
}

}  // namespace

Eigen::Matrix4d PriorCovariance(double listen_radius_m) {
  // Uniform over the listening disc: variance R^2 / 4 per axis; kappa, alpha as fusion's P0.
  const double v = listen_radius_m * listen_radius_m / 4.0;
  return Eigen::Vector4d(v, v, 1e-7, 2e-4).asDiagonal();
}

json BuildReport(const ReportInput& in) {
  const auto& sc = *in.scenario;
  const int64_t end_ns = in.start_ns + static_cast<int64_t>(in.duration_s * 1e9);
  json r;
  r["scenario"] = sc.name;
  r["duration_s"] = in.duration_s;
  r["mesh"] = in.mesh;
  r["outcome"] = in.outcome;
  double mi_live = 0, mi_total = 0;
  r["emitters"] = json::array();
  for (const auto& e : sc.emitters) {
    json je = {{"id", e.id}, {"truth", {e.x_m, e.y_m}}};
    auto it = in.estimates.find(e.id);
    if (it == in.estimates.end() || it->second.empty()) {
      je["final_error_m"] = -1;
      je["rms_error_m"] = -1;
      je["final_nees"] = -1;
      je["estimate"] = nullptr;
      r["emitters"].push_back(je);
      continue;
    }
    const auto& series = it->second;
    // The live estimate at the end of the flight (what reached the base in time), and the best
    // estimate at the end (the batch smoother over every measurement, backfill included).
    const EstimateSample* live_end = nullptr;
    const EstimateSample* final = nullptr;
    const EstimateSample* final_ukf = nullptr;
    for (const auto& s : series) {
      if (!s.batch && s.t_ns <= end_ns) live_end = &s;
      if (s.batch) final = &s;
      if (!s.batch) final_ukf = &s;
    }
    if (!final) final = final_ukf;
    // RMS of the live estimate's position error, once a second of the flight from the first
    // estimate.
    double se = 0;
    int n = 0;
    size_t k = 0;
    const EstimateSample* cur = nullptr;
    for (int64_t t = in.start_ns; t <= end_ns; t += 1'000'000'000) {
      while (k < series.size() && series[k].t_ns <= t) {
        if (!series[k].batch) cur = &series[k];
        ++k;
      }
      if (!cur) continue;
      const double err = PosError(*cur, e);
      se += err * err;
      ++n;
    }
    je["final_error_m"] = PosError(*final, e);
    je["final_estimator"] = final->batch ? "batch" : "ukf";
    je["final_nees"] = PosNees(*final, e);
    je["rms_error_m"] = n > 0 ? std::sqrt(se / n) : -1;
    je["measurements"] = final->measurements;
    je["estimate"] = {final->mean[0], final->mean[1], final->mean[2], final->mean[3]};
    je["two_sigma_m"] = 2.0 * std::sqrt(final->cov(0, 0) + final->cov(1, 1));
    if (live_end) {
      je["final_error_live_m"] = PosError(*live_end, e);
      je["final_nees_live"] = PosNees(*live_end, e);
      mi_live += Information(live_end->cov, sc.listen_radius_m);
    }
    mi_total += Information(final->cov, sc.listen_radius_m);
    r["emitters"].push_back(je);
  }
  // Mutual information that reached the base during the flight (live UKF), and with every
  // measurement once backfill completed.
  r["mutual_information"] = mi_live;
  r["mutual_information_total"] = mi_total;

  // Honest accounting (docs/mission.md): per aircraft and in total, produced = fused + rejected
  // (by reason) + lost; `lost` is what is left, signed, never clamped (a negative one would be a
  // measurement counted twice).
  uint64_t produced = 0, journalled_sum = 0, fused_total = 0, rejected_total = 0, missing_total = 0;
  json rejected_by_reason = {{"no_pose", 0}, {"invalid", 0}, {"lost_at_source", 0}};
  int64_t lost_total = 0;
  r["vehicles"] = json::array();
  std::vector<std::string> warnings;
  for (const auto& a : sc.aircraft) {
    const std::string v = std::to_string(a.id);
    // Per-vehicle sequence numbers are gap-free from 1: the journal's last seq is what was taken,
    // across ingest restarts. Fusion's highest seq of the vehicle is a floor (the launcher may have
    // missed the last ServiceHealth of a far or cut-off aircraft).
    auto dv = in.deliveries.find(a.id);
    const DeliverySample d = dv == in.deliveries.end() ? DeliverySample{} : dv->second;
    const uint64_t taken = std::max({Current(in, a.id, "ingest", "last_seq"),
                                     Current(in, a.id, "ingest", "measurements"), d.highest_seq});
    const uint64_t live = d.live;
    const uint64_t held = d.held;
    const uint64_t fused = d.live + d.late;
    const uint64_t rejected = d.no_pose + d.invalid + d.lost_at_source;
    const int64_t lost =
        static_cast<int64_t>(taken) - static_cast<int64_t>(fused) - static_cast<int64_t>(rejected);
    // The journal's last seq (its gauge survives ingest restarts; `measurements` counts only the
    // current process's).
    const uint64_t journalled = std::max(Current(in, a.id, "ingest", "last_seq"),
                                         Current(in, a.id, "ingest", "measurements"));
    produced += taken;
    journalled_sum += journalled;
    fused_total += fused;
    rejected_total += rejected;
    missing_total += d.missing;
    lost_total += lost;
    rejected_by_reason["no_pose"] = rejected_by_reason["no_pose"].get<uint64_t>() + d.no_pose;
    rejected_by_reason["invalid"] = rejected_by_reason["invalid"].get<uint64_t>() + d.invalid;
    rejected_by_reason["lost_at_source"] =
        rejected_by_reason["lost_at_source"].get<uint64_t>() + d.lost_at_source;
    json jv = {
        {"id", a.id},
        {"measurements_taken", taken},
        {"produced", taken},
        {"journalled", journalled},
        {"delivered_live", live},
        {"delivered_late", d.late},
        {"delivered_total", held},
        {"fused", fused},
        {"rejected",
         {{"no_pose", d.no_pose}, {"invalid", d.invalid}, {"lost_at_source", d.lost_at_source}}},
        {"missing", d.missing},
        {"lost", lost},
        {"delivery_ratio",
         taken > 0 ? static_cast<double>(live) / static_cast<double>(taken) : 0.0}};
    // Relay behaviour (ch. 6.2.3): measurements that arrived live while the aircraft's own direct
    // link to the base was below 5%, i.e. carried by the route through other aircraft.
    {
      uint64_t relayed = 0, prev_live = 0;
      double prev_t = -1;
      size_t k = 0;
      for (const auto& c : in.counters) {
        const double t = c.value("t", 0.0);
        const uint64_t l = c["live"].value(v, uint64_t{0});
        // The mesh sample in force over (prev_t, t]: the last one at or before prev_t.
        while (k + 1 < in.drops.size() && in.drops[k + 1].value("t", 0.0) <= prev_t) ++k;
        if (prev_t >= 0 && !in.drops.empty() && l > prev_live && t <= in.duration_s) {
          const auto& m = in.drops[k];
          const double direct = m.contains("direct") ? m["direct"].value(v, 1.0) : 1.0;
          if (direct < 0.05) relayed += l - prev_live;
        }
        prev_live = std::max(prev_live, l);
        prev_t = t;
      }
      jv["delivered_live_beyond_direct_range"] = relayed;
    }
    auto lk = in.links.find({a.id, 0});
    if (lk != in.links.end() && !lk->second.empty()) {
      double sum = 0;
      for (const auto& s : lk->second) sum += s.delivery;
      jv["heartbeat_delivery_to_base"] = sum / static_cast<double>(lk->second.size());
    }
    auto pl = in.plans.find(a.id);
    if (pl != in.plans.end() && !pl->second.empty()) {
      std::vector<double> t;
      for (const auto& p : pl->second) t.push_back(p.planning_time_s * 1e3);
      std::sort(t.begin(), t.end());
      jv["plans"] = pl->second.size();
      // Plans made with extrapolated (or absent) higher-priority plans: the epoch protocol's
      // misses, as the plan's flag says.
      jv["plans_extrapolated"] = std::count_if(pl->second.begin(), pl->second.end(),
                                               [](const PlanSample& p) { return p.extrapolated; });
      // The same over the flight alone (the drain that follows has perfect links).
      uint64_t in_flight = 0, extrapolated = 0;
      for (const auto& p : pl->second)
        if (p.t_ns >= in.start_ns && p.t_ns <= end_ns) ++in_flight, extrapolated += p.extrapolated;
      jv["plans_in_flight"] = {{"plans", in_flight}, {"extrapolated", extrapolated}};
      jv["planning_ms_p50"] = t[t.size() / 2];
      jv["planning_ms_p99"] =
          t[std::min(t.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(t.size())))];
    }
    // The epoch protocol (docs/planner.md): how often this aircraft planned with the true plans
    // of every aircraft before it, its formation role, and epochs it planned late or missed.
    const uint64_t followers = Total(in, a.id, "planner", "follower_epochs");
    const uint64_t true_plans = Total(in, a.id, "planner", "true_plan_epochs");
    const uint64_t missed = Total(in, a.id, "planner", "missed_epochs");
    const uint64_t over = Total(in, a.id, "planner", "over_budget_epochs");
    jv["planner"] = {
        {"epochs", Total(in, a.id, "planner", "epochs")},
        {"follower_epochs", followers},
        {"true_plan_epochs", true_plans},
        {"true_plan_share",
         followers ? static_cast<double>(true_plans) / static_cast<double>(followers) : 1.0},
        {"relay_epochs", Total(in, a.id, "planner", "relay_epochs")},
        {"sensor_epochs", Total(in, a.id, "planner", "sensor_epochs")},
        {"deadline_epochs", Total(in, a.id, "planner", "deadline_epochs")},
        {"missed_epochs", missed},
        {"over_budget_epochs", over}};
    if (missed > 0)
      warnings.push_back("planner " + std::to_string(a.id) + " missed " + std::to_string(missed) +
                         " epoch(s): it could not plan before the epoch began (machine too busy "
                         "for the speed?)");
    if (over > 0)
      warnings.push_back("planner " + std::to_string(a.id) + " ran over its wall-clock budget in " +
                         std::to_string(over) + " epoch(s)");
    r["vehicles"].push_back(jv);
  }
  r["warnings"] = warnings;
  r["measurements"] = {{"produced", produced},
                       {"journalled", journalled_sum},
                       {"fused", fused_total},
                       {"rejected", rejected_total},
                       {"rejected_by_reason", rejected_by_reason},
                       {"missing", missing_total},
                       {"lost", lost_total},
                       {"held", Current(in, 0, "fusion", "held")},
                       {"fused_live", Current(in, 0, "fusion", "fused_live")},
                       {"duplicates_dropped", Total(in, 0, "fusion", "duplicates")}};
  r["services"] = {{"processes", in.processes}, {"restarts", in.restarts}};
  MeshReport(in, &r);
  // Every service's latest counters, "<node>-<service>" (node 0 = the ground station).
  json counters = json::object();
  for (const auto& [key, c] : in.health) counters[std::to_string(key.first) + "-" + key.second] = c;
  r["counters"] = counters;
  return r;
}

json BuildTimeSeries(const ReportInput& in) {
  const auto& sc = *in.scenario;
  json t;
  t["scenario"] = sc.name;
  t["duration_s"] = in.duration_s;
  t["base"] = {sc.base.x(), sc.base.y()};
  for (const auto& e : sc.emitters)
    t["emitters"].push_back({{"id", e.id}, {"x", e.x_m}, {"y", e.y_m}});
  for (const auto& [id, series] : in.truth) {
    json x = json::array(), y = json::array(), ts = json::array();
    int64_t next = 0;
    for (const auto& s : series) {
      if (s.t_ns < next) continue;
      next = s.t_ns + 1'000'000'000;
      ts.push_back(Seconds(s.t_ns, in.start_ns));
      x.push_back(s.x);
      y.push_back(s.y);
    }
    t["trajectories"][std::to_string(id)] = {{"t", ts}, {"x", x}, {"y", y}};
  }
  for (const auto& e : sc.emitters) {
    auto it = in.estimates.find(e.id);
    if (it == in.estimates.end()) continue;
    json ukf = json::array(), batch = json::array();
    int64_t next = 0;
    for (const auto& s : it->second) {
      json p = {{"t", Seconds(s.t_ns, in.start_ns)},
                {"x", s.mean[0]},
                {"y", s.mean[1]},
                {"err", PosError(s, e)},
                {"bound", 2.0 * std::sqrt(std::max(0.0, s.cov(0, 0) + s.cov(1, 1)))},
                {"cov", {s.cov(0, 0), s.cov(0, 1), s.cov(1, 1)}},
                {"n", s.measurements}};
      if (s.batch) {
        batch.push_back(p);
      } else if (s.t_ns >= next) {
        next = s.t_ns + 1'000'000'000;
        ukf.push_back(p);
      }
    }
    t["estimates"][std::to_string(e.id)] = {{"ukf", ukf}, {"batch", batch}};
  }
  t["drops"] = in.drops;
  t["counters"] = in.counters;
  for (const auto& [key, series] : in.links) {
    if (key.second != 0) continue;
    json s = json::array();
    for (const auto& l : series) s.push_back({Seconds(l.t_ns, in.start_ns), l.delivery});
    t["link_status"][std::to_string(key.first)] = s;
  }
  return t;
}

json BuildSoakReport(const ReportInput& in, int faults_injected, const std::vector<json>& faults,
                     const std::map<std::pair<uint32_t, std::string>, MemoryStats>& memory,
                     const std::map<uint32_t, std::vector<std::pair<int64_t, uint64_t>>>& solve_us,
                     int64_t warmup_end_ns) {
  json base = BuildReport(in);
  json s;
  s["duration_s"] = in.duration_s;
  s["faults_injected"] = faults_injected;
  s["faults"] = faults;
  s["restarts"] = in.restarts;
  s["measurements"] = base["measurements"];
  s["vehicles"] = json::array();
  for (const auto& v : base["vehicles"]) {
    json a;
    for (const char* k : {"id", "produced", "journalled", "delivered_live", "delivered_late",
                          "fused", "rejected", "missing", "lost"})
      a[k] = v[k];
    s["vehicles"].push_back(a);
  }
  // Longest time any emitter went without a new estimate outside partitions (and their recovery).
  double max_gap = 0;
  const double end = in.duration_s;
  for (const auto& e : in.scenario->emitters) {
    auto it = in.estimates.find(e.id);
    if (it == in.estimates.end() || it->second.empty()) continue;
    double prev = -1;
    for (const auto& x : it->second) {
      const double t = Seconds(x.t_ns, in.start_ns);
      if (t > end) break;
      if (prev >= 0 && !InPartition(in, prev) && !InPartition(in, t))
        max_gap = std::max(max_gap, t - prev);
      prev = t;
    }
    if (prev >= 0 && !InPartition(in, prev)) max_gap = std::max(max_gap, end - prev);
  }
  s["max_estimate_gap_s"] = max_gap;
  uint64_t failsafe = 0, rejected = 0;
  for (const auto& a : in.scenario->aircraft)
    failsafe += Total(in, a.id, "gateway", "loiter_commands");
  for (const auto& [key, counters] : in.health)
    for (const auto& [name, v] : counters)
      if (name == "plans_rejected" || name == "setpoints_rejected") {
        rejected += v;
      } else {
        for (const char* prefix : {"rejected", "rx_", "bad_", "unknown_", "malformed", "too_"})
          if (name.rfind(prefix, 0) == 0 && name != "rx_ok" && name != "rx_lines") {
            rejected += v;
            break;
          }
      }
  s["failsafe_engagements"] = failsafe;
  s["rejected_inputs"] = rejected;
  json mem = json::object();
  bool within = true;
  // The slope of a process that ran at least half an hour after warm-up (shorter ones: noise).
  double slope_max = 0;
  bool have_slope = false;
  for (const auto& [key, v] : memory) {
    const double growth =
        v.first > 0 ? static_cast<double>(v.max) / static_cast<double>(v.first) - 1.0 : 0.0;
    mem[std::to_string(key.first) + "-" + key.second] = {{"after_warmup", v.first},
                                                         {"max", v.max},
                                                         {"growth", growth},
                                                         {"slope_mb_per_h", v.slope_mb_per_h},
                                                         {"slope_span_h", v.span_h}};
    if (growth > 0.10) within = false;
    if (v.span_h >= 0.5) {
      slope_max = have_slope ? std::max(slope_max, v.slope_mb_per_h) : v.slope_mb_per_h;
      have_slope = true;
    }
  }
  s["memory"] = mem;
  s["memory_within_10pct"] = within;
  s["memory_slope_mb_per_h_max"] = have_slope ? json(slope_max) : json(nullptr);
  // Fusion's batch solve time after warm-up: the first quarter against the last (flat when the
  // smoother's cost is bounded, docs/estimation.md).
  json solve = json::object();
  for (const auto& [node, series] : solve_us) {
    std::vector<std::pair<int64_t, uint64_t>> after;
    for (const auto& p : series)
      if (p.first >= warmup_end_ns) after.push_back(p);
    if (after.size() < 8) continue;
    const auto median_ms = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const size_t q = after.size() / 4;
    std::vector<double> first, last;
    double max_ms = 0;
    for (size_t i = 0; i < after.size(); ++i) {
      const double ms = after[i].second / 1000.0;
      max_ms = std::max(max_ms, ms);
      if (i < q) first.push_back(ms);
      if (i >= after.size() - q) last.push_back(ms);
    }
    const double a = median_ms(first), b = median_ms(last);
    solve[std::to_string(node)] = {{"first_quarter_median_ms", a},
                                   {"last_quarter_median_ms", b},
                                   {"last_over_first", a > 0 ? b / a : 0.0},
                                   {"max_ms", max_ms},
                                   {"periods", after.size()}};
  }
  s["fusion_solve"] = solve;
  s["outcome"] = in.outcome;
  return s;
}

std::string PlotScript() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& p : {exe.parent_path() / "../share/meshsense/mission/plots.py",
                            exe.parent_path() / "../../deploy/mission/plots.py"})
    if (fs::exists(p, ec)) return fs::weakly_canonical(p, ec).string();
  return std::string(MESHSENSE_SOURCE_DIR) + "/deploy/mission/plots.py";
}

}  // namespace meshsense::mission
