#pragma once
// The consumers of DDS samples, set up small for the fuzz targets: the real planner inputs and
// core (vehicle 2 of the order [1, 2], so vehicle 1's plan is extrapolated), gateway core (vehicle
// 1), fusion core, ingest core (with 40 journalled measurements to answer backfill from) and
// link-monitor core. Each target feeds its type to the consumers that read it.

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "services/fusion/fusion_core.h"
#include "services/gateway/gateway_core.h"
#include "services/ingest/ingest_core.h"
#include "services/linkmon/linkmon_core.h"
#include "services/planner/planner_inputs.h"
#include "tests/fuzz/targets/dds_input.h"

namespace meshsense::fuzz {

inline validate::Limits MissionLimits() {
  validate::Limits l;
  l.vehicles = {1, 2};
  return l;
}

struct Planner {
  static planner::PlannerConfig Config() {
    planner::PlannerConfig c;
    c.vehicle_id = 2;
    c.priority = {1, 2};
    c.ga.population = 6;
    c.ga.max_evaluations = 24;  // the protocol and the geometry, not the optimiser
    planner::PlannerConfig::SearchPrior sp;
    sp.emitter_id = 9;
    sp.prior.sensor = planning::Sensor::kRssi;
    sp.prior.mean = planning::Vec4(400, 300, 11.5, 3.5);
    sp.prior.cov = planning::Vec4(9e4, 9e4, 1e-7, 2e-4).asDiagonal();
    c.search.push_back(sp);
    return c;
  }
  Planner() : core(Config()), in(core, health, MissionLimits(), true) {
    msg::VehicleState own;
    own.vehicle_id(2);
    own.stamp_ns(kT0);
    own.x_m(100);
    own.z_m(100);
    own.speed_mps(18);
    in.OnVehicleState(own, kT0);
  }
  void Tick(int64_t now_ns) {
    const auto d = core.Tick(now_ns);
    if (!d.plan) return;
    Check(d.result.turn_rates.size() == static_cast<size_t>(Config().steps));
    for (double u : d.result.turn_rates) Check(std::isfinite(u));
    // What it publishes passes its peers' validation.
    Check(!validate::Check(planner::ToMsg(d.result, 2, now_ns), MissionLimits(), now_ns));
  }
  /// Ticks through the next epoch (6 s at 2 Hz): plans on what was received.
  void NextEpoch(Clocks c) {
    for (int i = 0; i < 12; ++i) {
      c.Advance(kS / 2);
      Tick(c.now);
    }
  }
  Health health;
  planner::PlannerCore core;
  planner::PlannerInputs in;
};

struct Gateway {
  static gateway::GatewayParams Params() {
    gateway::GatewayParams p;
    p.vehicle_id = 1;
    p.limits = MissionLimits();
    return p;
  }
  Gateway() : core(Params(), health, kT0) {}
  void Tick(int64_t now_ns) {
    core.OnEvent(autopilot::ApHeartbeat{autopilot::ApMode::kOffboard, true}, now_ns);
    core.OnEvent(autopilot::ApPosition{{100, 50, 100}}, now_ns);
    core.OnEvent(autopilot::ApSpeed{18, 18}, now_ns);
    const gateway::Actions a = core.Tick(now_ns);
    if (a.setpoint) {
      Check(std::isfinite(a.setpoint->turn_rate_rps) && std::isfinite(a.setpoint->bank_rad));
      Check(std::abs(a.setpoint->turn_rate_rps) <= Params().airframe.omega_max_rps * 1.001);
    }
    core.TakeState(1);
  }
  Health health;
  gateway::GatewayCore core;
};

struct Fusion {
  Fusion() {
    unlink(Path().c_str());
    fusion::FusionOptions o;
    o.journal.path = Path();
    o.journal.sync_interval_s = 3600;  // no background fdatasync while fuzzing
    o.vehicles = {1, 2};
    o.gaussian_sum.listen_radius_m = 150;  // few components: more executions per second
    core = std::make_unique<fusion::FusionCore>(o, health);
  }
  ~Fusion() {
    core.reset();
    unlink(Path().c_str());
  }
  void Tick(int64_t now_ns, int64_t steady_ns) {
    estimates.clear();
    requests.clear();
    jobs.clear();
    core->DueEstimates(steady_ns, kS / 10, &estimates);
    core->DueRequests(now_ns, steady_ns, &requests);
    for (const auto& r : requests) Check(!validate::Check(r, MissionLimits(), now_ns));
    core->DueBatchJobs(steady_ns, true, kS, &jobs);
    for (const auto& j : jobs) core->BatchDone(j.emitter_id);
    core->Flush();
  }
  /// One record: feed (when it deserialised), tick when asked; what is held never shrinks.
  void Step(const std::function<void()>& feed, const Clocks& t, bool tick) {
    if (feed) feed();
    if (tick) Tick(t.now, t.steady);
    Check(core->held() >= held);
    held = core->held();
  }
  static std::string Path() { return TempPath("fusion"); }
  uint64_t held = 0;
  Health health;
  std::unique_ptr<fusion::FusionCore> core;
  std::vector<msg::TargetEstimate> estimates;
  std::vector<msg::BackfillRequest> requests;
  std::vector<fusion::BatchJob> jobs;
};

struct Ingest {
  Ingest() {
    unlink(Path().c_str());
    ingest::IngestOptions o;
    o.vehicle_id = 1;
    o.node_id = 1;
    o.journal.path = Path();
    o.journal.sync_interval_s = 3600;
    o.limits = MissionLimits();
    core = std::make_unique<ingest::IngestCore>(o, health);
    std::string lines;
    for (int i = 0; i < 40; ++i) lines += "1," + std::to_string(100 + i) + "\n";
    std::vector<msg::RssiMeasurement> out;
    core->OnBytes(lines.data(), lines.size(), kT0, &out);
  }
  ~Ingest() {
    core.reset();
    unlink(Path().c_str());
  }
  /// Drains the current backfill answer (bounded); every chunk holds journalled seqs.
  void Tick(int64_t now_ns, int64_t steady_ns) {
    msg::MeasurementBatch b;
    for (int i = 0; i < 8 && core->NextBackfillChunk(steady_ns, now_ns, &b); ++i) {
      Check(b.samples().size() <= 24);
      for (const auto& s : b.samples()) Check(s.seq() >= 1 && s.seq() <= core->last_seq());
    }
  }
  static std::string Path() { return TempPath("ingest"); }
  Health health;
  std::unique_ptr<ingest::IngestCore> core;
};

struct Linkmon {
  /// The link monitor of node `vehicle` (0: the ground station).
  static linkmon::LinkmonOptions Options(uint32_t vehicle) {
    linkmon::LinkmonOptions o;
    o.node_id = vehicle;
    o.vehicle_id = vehicle;
    o.fit = true;
    o.limits = MissionLimits();
    return o;
  }
  explicit Linkmon(uint32_t vehicle) : core(Options(vehicle), health) {}
  void Tick(int64_t now_ns) {
    for (const auto& [from, t] : core.links()) {
      const double r = t.Ratio(now_ns, kS);
      Check(r >= 0 && r <= 1);
      Check(std::isfinite(t.last_distance_m()));
    }
    Check(core.observations().delivered() <= core.observations().total());
  }
  Health health;
  linkmon::LinkmonCore core;
};

// Valid samples, for the seeds.
inline msg::Plan GoodPlan(uint32_t vehicle, uint32_t epoch, int64_t start_ns, double rate) {
  msg::Plan p;
  p.vehicle_id(vehicle);
  p.node_id(vehicle);
  p.stamp_ns(start_ns - 3 * kS);
  p.epoch(epoch);
  p.start_ns(start_ns);
  p.dt_s(1.0);
  p.x0_m(100.0 * vehicle);
  p.y0_m(20);
  p.psi0_rad(0.5);
  p.speed_mps(18);
  p.altitude_m(100);
  for (int i = 0; i < 10; ++i) {
    p.turn_rates().push_back(rate);
    msg::PlanPoint q;
    q.x_m(static_cast<float>(100.0 * vehicle + 18 * i));
    q.y_m(20);
    q.psi_rad(0.5f);
    p.predicted().push_back(q);
  }
  p.priority(vehicle);
  return p;
}

inline msg::VehicleState GoodState(uint32_t vehicle, int64_t t, double x) {
  msg::VehicleState s;
  s.vehicle_id(vehicle);
  s.node_id(vehicle);
  s.stamp_ns(t);
  s.x_m(x);
  s.y_m(50);
  s.z_m(100);
  s.psi_rad(0.3);
  s.speed_mps(18);
  s.turn_rate_rps(0.1);
  s.mode(msg::MODE_OFFBOARD);
  return s;
}

inline msg::TargetEstimate GoodEstimate(uint32_t emitter, int64_t t, bool batch) {
  msg::TargetEstimate e;
  e.emitter_id(emitter);
  e.estimator(batch ? msg::ESTIMATOR_BATCH : msg::ESTIMATOR_UKF);
  e.stamp_ns(t);
  e.mean({500, 300, 11.5, 3.5});
  const double d[4] = {400, 300, 1e-7, 2e-4};
  for (int i = 0; i < 4; ++i) e.covariance()[5 * i] = d[i];
  e.covariance()[1] = e.covariance()[4] = 100;
  e.measurements(50);
  e.late(5);
  return e;
}

inline msg::Heartbeat GoodHeartbeat(uint32_t node, uint32_t seq, int64_t t) {
  msg::Heartbeat h;
  h.node_id(node);
  h.seq(seq);
  h.stamp_ns(t);
  h.x_m(100.0f * node);
  h.z_m(100);
  h.period_ms(1000);
  return h;
}

inline msg::RssiSample GoodSample(uint64_t seq, int64_t t) {
  msg::RssiSample s;
  s.seq(seq);
  s.stamp_ns(t);
  s.emitter_id(1);
  s.rssi_dbm(-70.0f - static_cast<float>(seq % 7));
  s.pose().x_m(100.0 + 5.0 * static_cast<double>(seq));
  s.pose().y_m(40);
  s.pose().z_m(100);
  s.flags(0x03);
  return s;
}

}  // namespace meshsense::fuzz
