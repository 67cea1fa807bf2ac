#include "common/validate/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace meshsense::validate {
namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kNow = 1'700'000'000 * kS;
const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

Limits Mission() {
  Limits l;
  l.vehicles = {1, 2, 3};
  return l;
}

msg::Plan GoodPlan() {
  msg::Plan p;
  p.vehicle_id(1);
  p.epoch(7);
  p.start_ns(kNow + 2 * kS);
  p.stamp_ns(kNow);
  p.dt_s(1.0);
  p.x0_m(100);
  p.y0_m(-50);
  p.psi0_rad(0.3);
  p.speed_mps(18);
  p.altitude_m(100);
  for (int i = 0; i < 10; ++i) {
    p.turn_rates().push_back(0.1 * (i % 3));
    msg::PlanPoint q;
    q.x_m(100.0f + 18.0f * i);
    q.y_m(-50);
    q.psi_rad(0.3f);
    p.predicted().push_back(q);
  }
  return p;
}

msg::VehicleState GoodState() {
  msg::VehicleState s;
  s.vehicle_id(2);
  s.stamp_ns(kNow - kS / 10);
  s.x_m(10);
  s.y_m(20);
  s.z_m(100);
  s.psi_rad(1);
  s.speed_mps(18);
  s.turn_rate_rps(0.2);
  s.roll_rad(0.3);
  s.mode(msg::MODE_OFFBOARD);
  return s;
}

msg::TargetEstimate GoodEstimate() {
  msg::TargetEstimate e;
  e.emitter_id(1);
  e.stamp_ns(kNow - kS);
  e.mean({800, 500, 11.5, 3.5});
  const double d[4] = {100, 200, 1e-7, 2e-4};
  for (int i = 0; i < 4; ++i) e.covariance()[5 * i] = d[i];
  e.covariance()[1] = e.covariance()[4] = 50;  // correlated x, y
  e.measurements(10);
  e.late(2);
  return e;
}

TEST(Validate, GoodSamplesPass) {
  const Limits l = Mission();
  EXPECT_FALSE(Check(GoodPlan(), l, kNow)) << Check(GoodPlan(), l, kNow).detail;
  EXPECT_FALSE(Check(GoodState(), l, kNow));
  EXPECT_FALSE(Check(GoodEstimate(), l, kNow)) << Check(GoodEstimate(), l, kNow).detail;
  msg::LinkModel m;
  m.stamp_ns(kNow);
  m.center_m(461);
  m.width_m(195);
  m.offset(0.085);
  m.source(msg::LINK_FITTED);
  EXPECT_FALSE(Check(m, l, kNow));
  msg::Heartbeat h;
  h.node_id(0);
  h.stamp_ns(kNow);
  h.z_m(2);
  h.period_ms(1000);
  EXPECT_FALSE(Check(h, l, kNow));
}

TEST(Validate, PlanStepLengthAndRates) {
  const Limits l = Mission();
  for (double dt : {1e-10, 0.0, -1.0, 1e12, kNan, kInf}) {
    msg::Plan p = GoodPlan();
    p.dt_s(dt);
    EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_dt") << dt;
  }
  for (double u : {kNan, kInf, -kInf, 1e6}) {
    msg::Plan p = GoodPlan();
    p.turn_rates()[3] = u;
    EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_turn_rate") << u;
  }
  msg::Plan empty = GoodPlan();
  empty.turn_rates().clear();
  EXPECT_EQ(Check(empty, l, kNow).counter, "rejected_plan_steps");
  msg::Plan huge = GoodPlan();
  huge.turn_rates().assign(1000, 0.0);  // beyond the IDL's bound (a hand-made sample)
  EXPECT_EQ(Check(huge, l, kNow).counter, "rejected_plan_steps");
  msg::Plan long_steps = GoodPlan();
  long_steps.dt_s(60);  // 10 x 60 s: beyond the 600 s horizon
  long_steps.turn_rates().push_back(0);
  EXPECT_EQ(Check(long_steps, l, kNow).counter, "rejected_plan_steps");
}

TEST(Validate, PlanIdsValuesAndStamps) {
  const Limits l = Mission();
  msg::Plan p = GoodPlan();
  p.vehicle_id(9);
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_vehicle");
  p = GoodPlan();
  p.speed_mps(0);
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_value");
  p = GoodPlan();
  p.x0_m(kNan);
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_value");
  p = GoodPlan();
  p.predicted()[2].y_m(std::numeric_limits<float>::infinity());
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_value");
  p = GoodPlan();
  p.start_ns(kNow + 3600 * kS);  // an hour ahead
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_stamp");
  p.start_ns(std::numeric_limits<int64_t>::min());
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_stamp");
  p.start_ns(kNow - 2 * 3600 * kS);
  EXPECT_EQ(Check(p, l, kNow).counter, "rejected_plan_stamp");
  // An invalid (simulated, not yet started) clock judges only the sign of the stamp.
  p.start_ns(kNow + 3600 * kS);
  EXPECT_FALSE(Check(p, l, 0));
  // With no vehicle list, any id in [1, 254] is known.
  Limits open;
  p = GoodPlan();
  p.vehicle_id(200);
  EXPECT_FALSE(Check(p, open, kNow));
  p.vehicle_id(0);
  EXPECT_EQ(Check(p, open, kNow).counter, "rejected_plan_vehicle");
}

TEST(Validate, VehicleState) {
  const Limits l = Mission();
  msg::VehicleState s = GoodState();
  s.vehicle_id(0);
  EXPECT_EQ(Check(s, l, kNow).counter, "rejected_state_vehicle");
  for (auto bad :
       {+[](msg::VehicleState& v) { v.x_m(kNan); }, +[](msg::VehicleState& v) { v.y_m(1e9); },
        +[](msg::VehicleState& v) { v.z_m(-1e5); }, +[](msg::VehicleState& v) { v.speed_mps(-1); },
        +[](msg::VehicleState& v) { v.turn_rate_rps(kInf); },
        +[](msg::VehicleState& v) { v.psi_rad(kNan); },
        +[](msg::VehicleState& v) { v.mode(static_cast<msg::FlightMode>(77)); }}) {
    s = GoodState();
    bad(s);
    EXPECT_EQ(Check(s, l, kNow).counter, "rejected_state_value");
  }
  s = GoodState();
  s.stamp_ns(kNow + 60 * kS);
  EXPECT_EQ(Check(s, l, kNow).counter, "rejected_state_stamp");
  s.stamp_ns(kNow - 3600 * kS);
  EXPECT_EQ(Check(s, l, kNow).counter, "rejected_state_stamp");
}

TEST(Validate, EstimateCovariance) {
  const Limits l = Mission();
  msg::TargetEstimate e = GoodEstimate();
  e.covariance()[5] = kNan;
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_covariance");
  e = GoodEstimate();
  e.covariance()[1] = 500;  // |c_xy| > sqrt(c_xx c_yy): indefinite
  e.covariance()[4] = 500;
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_covariance");
  e = GoodEstimate();
  e.covariance()[1] = 10;  // asymmetric
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_covariance");
  e = GoodEstimate();
  e.covariance()[0] = -1;
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_covariance");
  // Pairwise bounded yet indefinite (a 3x3 block with all correlations -0.9 is not PSD).
  double c[16] = {};
  for (int i = 0; i < 4; ++i) c[5 * i] = 1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) c[4 * i + j] = -0.9;
  EXPECT_FALSE(ValidCovariance(c, 1e12));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) c[4 * i + j] = 0.4;
  EXPECT_TRUE(ValidCovariance(c, 1e12));
  e = GoodEstimate();
  e.mean()[0] = kInf;
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_value");
  e = GoodEstimate();
  e.stamp_ns(kNow + 3600 * kS);  // a future stamp would win over every real estimate
  EXPECT_EQ(Check(e, l, kNow).counter, "rejected_estimate_stamp");
}

TEST(Validate, LinkModel) {
  const Limits l = Mission();
  msg::LinkModel m;
  m.stamp_ns(kNow);
  m.center_m(461);
  m.width_m(0);
  m.offset(0.085);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_link_model_value");
  m.width_m(195);
  m.offset(kNan);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_link_model_value");
  m.offset(1.5);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_link_model_value");
  m.offset(0.1);
  m.stamp_ns(kNow + 100 * kS);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_link_model_stamp");
}

TEST(Validate, BackfillRequest) {
  const Limits l = Mission();
  msg::BackfillRequest r;
  r.vehicle_id(1);
  r.stamp_ns(kNow);
  msg::SeqRange a;
  a.first(10);
  a.last(20);
  r.missing().push_back(a);
  EXPECT_FALSE(Check(r, l, kNow));
  r.vehicle_id(7);
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_vehicle");
  r.vehicle_id(1);
  r.missing()[0].last(5'000'000);  // millions of seqs
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_range");
  r.missing()[0].last(5);  // first > last
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_range");
  r.missing()[0].first(0);
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_range");
  r.missing()[0].first(1);
  r.missing()[0].last(~uint64_t{0});
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_range");
  // Many ranges that add up to more than the span.
  r.missing().clear();
  for (uint64_t i = 0; i < 30; ++i) {
    a.first(1 + i * 100'000);
    a.last(a.first() + 99'999);
    r.missing().push_back(a);
  }
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_range");
  r.missing().clear();
  r.stamp_ns(kNow + 1000 * kS);
  EXPECT_EQ(Check(r, l, kNow).counter, "rejected_backfill_stamp");
}

TEST(Validate, HeartbeatAndBatch) {
  const Limits l = Mission();
  msg::Heartbeat h;
  h.node_id(5);
  h.stamp_ns(kNow);
  h.period_ms(1000);
  EXPECT_EQ(Check(h, l, kNow).counter, "rejected_heartbeat_node");
  h.node_id(2);
  h.x_m(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(Check(h, l, kNow).counter, "rejected_heartbeat_value");
  h.x_m(0);
  h.period_ms(0);
  EXPECT_EQ(Check(h, l, kNow).counter, "rejected_heartbeat_value");
  h.period_ms(1000);
  h.stamp_ns(kNow + 30 * kS);
  EXPECT_EQ(Check(h, l, kNow).counter, "rejected_heartbeat_stamp");

  msg::MeasurementBatch b;
  b.vehicle_id(3);
  b.stamp_ns(kNow);
  msg::RssiSample s;
  s.seq(5);
  b.samples().push_back(s);
  EXPECT_FALSE(Check(b, l, kNow));
  b.samples()[0].seq(0);
  EXPECT_EQ(Check(b, l, kNow).counter, "rejected_batch_seq");
  b.samples()[0].seq(5);
  b.vehicle_id(4);
  EXPECT_EQ(Check(b, l, kNow).counter, "rejected_batch_vehicle");
}

TEST(Validate, SampleContent) {
  Limits l;
  msg::RssiSample s;
  s.seq(1);
  s.stamp_ns(kNow);
  s.rssi_dbm(-70);
  s.flags(0x01);
  s.pose().z_m(100);
  EXPECT_EQ(CheckSample(s, l, kNow), nullptr);
  s.rssi_dbm(std::numeric_limits<float>::quiet_NaN());
  EXPECT_STREQ(CheckSample(s, l, kNow), "bad_rssi");
  s.rssi_dbm(-70);
  s.stamp_ns(kNow + 10 * kS);
  EXPECT_STREQ(CheckSample(s, l, kNow), "bad_stamp");
  s.stamp_ns(kNow);
  s.pose().x_m(kInf);
  EXPECT_STREQ(CheckSample(s, l, kNow), "bad_pose");
  s.flags(0);  // no pose claimed: the pose is not judged
  EXPECT_EQ(CheckSample(s, l, kNow), nullptr);
}

TEST(Validate, Measurement) {
  const Limits l = Mission();
  msg::RssiMeasurement m;
  m.vehicle_id(1);
  m.sample().seq(3);
  EXPECT_FALSE(Check(m, l, kNow));
  m.sample().seq(0);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_measurement_seq");
  m.sample().seq(3);
  m.vehicle_id(999);
  EXPECT_EQ(Check(m, l, kNow).counter, "rejected_measurement_vehicle");
}

}  // namespace
}  // namespace meshsense::validate
