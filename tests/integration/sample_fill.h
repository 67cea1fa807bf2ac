#pragma once
// Deterministic, non-default values in every field of every topic type, so a round trip through
// DDS can be checked with the generated operator==.

#include <cstdint>

#include "common/dds/topics.h"

namespace meshsense::testing {

inline msg::SensorPose FillPose(double k) {
  msg::SensorPose p;
  p.x_m(101.5 + k);
  p.y_m(-202.25 - k);
  p.z_m(100.0 + k);
  p.psi_rad(static_cast<float>(0.75 + k));
  return p;
}

inline msg::RssiSample FillSample(uint64_t seq) {
  msg::RssiSample s;
  s.seq(seq);
  s.stamp_ns(1'700'000'000'123'456'789LL + static_cast<int64_t>(seq));
  s.emitter_id(7);
  s.rssi_dbm(-71.5f);
  s.pose(FillPose(static_cast<double>(seq)));
  s.flags(0x03);
  return s;
}

inline void Fill(msg::VehicleState& v) {
  v.vehicle_id(3);
  v.stamp_ns(1'700'000'000'000'000'001LL);
  v.node_id(3);
  v.x_m(1.5);
  v.y_m(-2.5);
  v.z_m(120.0);
  v.psi_rad(0.3);
  v.speed_mps(14.0);
  v.turn_rate_rps(-0.2);
  v.roll_rad(0.1);
  v.mode(msg::MODE_LOITER);
  v.plan_epoch(42);
}
inline void Fill(msg::Plan& p) {
  p.vehicle_id(2);
  p.stamp_ns(5);
  p.node_id(2);
  p.epoch(17);
  p.start_ns(1'700'000'000'500'000'000LL);
  p.dt_s(1.0);
  p.x0_m(10);
  p.y0_m(20);
  p.psi0_rad(-1.0);
  p.speed_mps(18);
  p.altitude_m(100);
  for (int i = 0; i < 10; ++i) {
    p.turn_rates().push_back(0.01 * i - 0.05);
    msg::PlanPoint pt;
    pt.x_m(static_cast<float>(i));
    pt.y_m(static_cast<float>(-i));
    pt.psi_rad(0.1f * static_cast<float>(i));
    p.predicted().push_back(pt);
  }
  p.utility(3.25);
  p.planning_time_s(0.012);
  p.evaluations(5000);
  p.priority(2);
  p.flags(1);
}
inline void Fill(msg::RssiMeasurement& m) {
  m.vehicle_id(1);
  m.node_id(1);
  m.sample(FillSample(99));
}
inline void Fill(msg::BearingMeasurement& m) {
  m.vehicle_id(1);
  m.node_id(1);
  m.seq(5);
  m.stamp_ns(77);
  m.target_id(2);
  m.bearing_rad(-2.9);
  m.sigma_rad(0.1745);
  m.pose(FillPose(3));
}
inline void Fill(msg::BackfillRequest& r) {
  r.vehicle_id(2);
  r.stamp_ns(88);
  r.node_id(0);
  r.request_id(12);
  r.highest_seen(5000);
  for (uint64_t i = 0; i < 32; ++i) {
    msg::SeqRange g;
    g.first(100 * i + 1);
    g.last(100 * i + 50);
    r.missing().push_back(g);
  }
}
inline void Fill(msg::MeasurementBatch& b) {
  b.vehicle_id(2);
  b.stamp_ns(99);
  b.node_id(2);
  b.request_id(12);
  b.chunk(3);
  b.last(true);
  for (uint64_t i = 0; i < 24; ++i) b.samples().push_back(FillSample(1000 + i));
}
inline void Fill(msg::TargetEstimate& e) {
  e.emitter_id(4);
  e.estimator(msg::ESTIMATOR_BATCH);
  e.stamp_ns(123);
  e.node_id(0);
  e.mean({1250.0, -30.0, 11.5, 3.5});
  for (int i = 0; i < 16; ++i) e.covariance()[i] = (i % 5 == 0) ? 10.0 + i : 0.5 * i;
  e.measurements(12345);
  e.late(321);
}
inline void Fill(msg::Heartbeat& h) {
  h.node_id(2);
  h.seq(4000000000u);
  h.stamp_ns(1);
  h.x_m(1.f);
  h.y_m(2.f);
  h.z_m(3.f);
  h.period_ms(1000);
  h.reserved(7);
}
inline void Fill(msg::LinkStatus& s) {
  s.from_node(2);
  s.to_node(0);
  s.stamp_ns(9);
  s.delivery_ratio(0.415);
  s.samples(30);
  s.window_s(30);
  s.distance_m(461);
  s.batman_tq(-1);
}
inline void Fill(msg::LinkModel& m) {
  m.node_id(0);
  m.stamp_ns(10);
  m.center_m(461);
  m.width_m(195);
  m.offset(0.085);
  m.source(msg::LINK_FITTED);
  m.observations(500);
  m.rmse(0.05);
  m.log_likelihood(-0.4);
}
inline void Fill(msg::ServiceHealth& h) {
  h.node_id(1);
  h.service("ingest");
  h.stamp_ns(11);
  h.state(msg::STATE_DEGRADED);
  h.detail("serial device /dev/ttyUSB0 missing");
  h.uptime_s(12.5);
  h.pid(4242);
  h.rss_bytes(1 << 24);
  for (int i = 0; i < 32; ++i) {
    msg::Counter c;
    c.name("counter_" + std::to_string(i));
    c.value(static_cast<uint64_t>(i) * 1000);
    h.counters().push_back(c);
  }
}
inline void Fill(msg::DeliveryReport& r) {
  r.node_id(0);
  r.stamp_ns(12);
  for (uint32_t v = 1; v <= 4; ++v) {
    msg::VehicleDelivery d;
    d.vehicle_id(v);
    d.highest_seq(1000 * v);
    d.held(990 * v);
    d.live(900 * v);
    d.late(90 * v);
    d.missing(10 * v);
    d.no_pose(5 * v);
    d.invalid(3 * v);
    d.lost_at_source(2 * v);
    r.vehicles().push_back(d);
  }
}
inline void Fill(msg::SimClock& c) {
  c.sim_ns(1'700'000'000'000'000'000LL);
  c.wall_ns(1'700'000'000'000'000'777LL);
  c.speed(10.0);
  c.running(true);
}

}  // namespace meshsense::testing
