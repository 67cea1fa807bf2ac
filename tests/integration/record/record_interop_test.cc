// meshsense-record against independent MCAP readers: a real meshsense-record process records
// samples this test publishes (every kind of IDL construct: keys, enums, bounded strings and
// sequences, arrays, nested structs, booleans, 64-bit integers), then the npm packages Foxglove
// reads MCAP with (@mcap/core stream and indexed readers, @mcap/support's zstd) read every record
// back, check the summary and every CRC, and @foxglove/omgidl-serialization decodes every message
// from the schema embedded in the file (tests/interop/mcap_interop.mjs). The decoded field values
// must equal what was published, and our own reader must agree.

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/dds/raw.h"
#include "common/mcap/reader.h"
#include "tests/integration/datapath/datapath_harness.h"

namespace meshsense::testing {
namespace {

using nlohmann::json;

constexpr int kPerTopic = 20;
constexpr uint32_t kNode = 3;

msg::VehicleState MakeState(int i) {
  msg::VehicleState v;
  v.vehicle_id(kNode);
  v.stamp_ns(1'760'000'000'123'456'789LL + i);  // beyond 2^53: exact only as a 64-bit integer
  v.node_id(kNode);
  v.x_m(100.25 + i);
  v.y_m(-3.5 * i);
  v.z_m(120.0);
  v.psi_rad(0.1 * i);
  v.speed_mps(17.0);
  v.turn_rate_rps(-0.01 * i);
  v.roll_rad(0.001);
  v.mode(i % 2 ? msg::MODE_LOITER : msg::MODE_OFFBOARD);
  v.plan_epoch(7 + i);
  return v;
}
json Expected(const msg::VehicleState& v) {
  return {{"vehicle_id", v.vehicle_id()},
          {"stamp_ns", v.stamp_ns()},
          {"node_id", v.node_id()},
          {"x_m", v.x_m()},
          {"y_m", v.y_m()},
          {"z_m", v.z_m()},
          {"psi_rad", v.psi_rad()},
          {"speed_mps", v.speed_mps()},
          {"turn_rate_rps", v.turn_rate_rps()},
          {"roll_rad", v.roll_rad()},
          {"mode", static_cast<int>(v.mode())},
          {"plan_epoch", v.plan_epoch()}};
}

msg::Plan MakePlan(int i) {
  msg::Plan p;
  p.vehicle_id(kNode);
  p.stamp_ns(1'760'000'001'000'000'000LL + i);
  p.node_id(kNode);
  p.epoch(i);
  p.start_ns(1'760'000'002'000'000'000LL);
  p.dt_s(0.5);
  p.x0_m(1.0);
  p.y0_m(2.0);
  p.psi0_rad(0.3);
  p.speed_mps(18.0);
  p.altitude_m(100.0);
  for (int k = 0; k < 3 + i % 5; ++k) {
    p.turn_rates().push_back(0.01 * k - 0.02);
    msg::PlanPoint pt;
    pt.x_m(1.5f * k);
    pt.y_m(-0.25f * k);
    pt.psi_rad(0.125f);
    p.predicted().push_back(pt);
  }
  p.utility(3.25);
  p.planning_time_s(0.01);
  p.evaluations(1000 + i);
  p.priority(1);
  p.flags(i % 2);
  for (int k = 0; k < 1 + i % 3; ++k) {
    msg::RoleAssignment r;
    r.vehicle_id(k + 1);
    r.role(k % 2);
    r.relay_index(k);
    r.target(k == 2 ? 0xff : 0);
    r.goal_x_m(400.5f * k);
    r.goal_y_m(-12.25f);
    p.formation().push_back(r);
  }
  p.formation_shares({1, static_cast<uint8_t>(i % 4)});
  return p;
}
json Expected(const msg::Plan& p) {
  json pred = json::array();
  for (const auto& pt : p.predicted())
    pred.push_back({{"x_m", pt.x_m()}, {"y_m", pt.y_m()}, {"psi_rad", pt.psi_rad()}});
  json formation = json::array();
  for (const auto& r : p.formation())
    formation.push_back({{"vehicle_id", r.vehicle_id()},
                         {"role", r.role()},
                         {"relay_index", r.relay_index()},
                         {"target", r.target()},
                         {"goal_x_m", r.goal_x_m()},
                         {"goal_y_m", r.goal_y_m()}});
  return {{"vehicle_id", p.vehicle_id()},
          {"stamp_ns", p.stamp_ns()},
          {"node_id", p.node_id()},
          {"epoch", p.epoch()},
          {"start_ns", p.start_ns()},
          {"dt_s", p.dt_s()},
          {"x0_m", p.x0_m()},
          {"y0_m", p.y0_m()},
          {"psi0_rad", p.psi0_rad()},
          {"speed_mps", p.speed_mps()},
          {"altitude_m", p.altitude_m()},
          {"turn_rates", p.turn_rates()},
          {"predicted", pred},
          {"utility", p.utility()},
          {"planning_time_s", p.planning_time_s()},
          {"evaluations", p.evaluations()},
          {"priority", p.priority()},
          {"flags", p.flags()},
          {"formation", formation},
          {"formation_shares", p.formation_shares()}};
}

msg::MeasurementBatch MakeBatch(int i) {
  msg::MeasurementBatch b;
  b.vehicle_id(kNode);
  b.stamp_ns(1'760'000'003'000'000'000LL + i);
  b.node_id(kNode);
  b.request_id(i + 1);
  b.chunk(i);
  b.last(i % 3 == 0);
  for (int k = 0; k < 1 + i % 24; ++k) {
    msg::RssiSample s;
    s.seq(1'000'000'000'000ull + 24 * i + k);
    s.stamp_ns(1'760'000'004'000'000'000LL + k);
    s.emitter_id(5 + k % 2);
    s.rssi_dbm(-70.5f - k);
    s.pose().x_m(10.0 * k);
    s.pose().y_m(-1.0 * k);
    s.pose().z_m(100.0);
    s.pose().psi_rad(0.5f);
    s.flags(0x3);
    b.samples().push_back(s);
  }
  return b;
}
json Expected(const msg::MeasurementBatch& b) {
  json samples = json::array();
  for (const auto& s : b.samples())
    samples.push_back({{"seq", s.seq()},
                       {"stamp_ns", s.stamp_ns()},
                       {"emitter_id", s.emitter_id()},
                       {"rssi_dbm", s.rssi_dbm()},
                       {"pose",
                        {{"x_m", s.pose().x_m()},
                         {"y_m", s.pose().y_m()},
                         {"z_m", s.pose().z_m()},
                         {"psi_rad", s.pose().psi_rad()}}},
                       {"flags", s.flags()}});
  return {{"vehicle_id", b.vehicle_id()},
          {"stamp_ns", b.stamp_ns()},
          {"node_id", b.node_id()},
          {"request_id", b.request_id()},
          {"chunk", b.chunk()},
          {"last", b.last()},
          {"samples", samples}};
}

msg::ServiceHealth MakeHealth(int i) {
  msg::ServiceHealth h;
  h.node_id(kNode);
  h.service("interop-" + std::to_string(i));
  h.stamp_ns(1'760'000'005'000'000'000LL + i);
  h.state(i % 2 ? msg::STATE_DEGRADED : msg::STATE_OK);
  h.detail(i % 2 ? "no VehicleState for 3 s" : "");
  h.uptime_s(1.5 * i);
  h.pid(4242);
  h.rss_bytes(123'456'789'012ull);
  for (int k = 0; k < i % 4; ++k) {
    msg::Counter c;
    c.name("counter_" + std::to_string(k));
    c.value(18'000'000'000'000'000'000ull - k);  // close to 2^64
    h.counters().push_back(c);
  }
  return h;
}
json Expected(const msg::ServiceHealth& h) {
  json counters = json::array();
  for (const auto& c : h.counters()) counters.push_back({{"name", c.name()}, {"value", c.value()}});
  return {{"node_id", h.node_id()},   {"service", h.service()},
          {"stamp_ns", h.stamp_ns()}, {"state", static_cast<int>(h.state())},
          {"detail", h.detail()},     {"uptime_s", h.uptime_s()},
          {"pid", h.pid()},           {"rss_bytes", h.rss_bytes()},
          {"counters", counters}};
}

msg::TargetEstimate MakeEstimate(int i) {
  msg::TargetEstimate e;
  e.emitter_id(100 + i);  // a key each: keep-last-1 keeps them all
  e.estimator(msg::ESTIMATOR_BATCH);
  e.stamp_ns(1'760'000'006'000'000'000LL + i);
  e.node_id(0);
  for (int k = 0; k < 4; ++k) e.mean()[k] = 10.0 * i + k;
  for (int k = 0; k < 16; ++k)
    e.covariance()[k] = k == 0 || k == 5 || k == 10 || k == 15 ? 4.0 : 0.5;
  e.measurements(1000 + i);
  e.late(i);
  return e;
}
json Expected(const msg::TargetEstimate& e) {
  return {{"emitter_id", e.emitter_id()},
          {"estimator", static_cast<int>(e.estimator())},
          {"stamp_ns", e.stamp_ns()},
          {"node_id", e.node_id()},
          {"mean", std::vector<double>(e.mean().begin(), e.mean().end())},
          {"covariance", std::vector<double>(e.covariance().begin(), e.covariance().end())},
          {"measurements", e.measurements()},
          {"late", e.late()}};
}

msg::SimClock MakeClock(int i) {
  msg::SimClock c;
  c.sim_ns(1'760'000'007'000'000'000LL + 50'000'000LL * i);
  c.wall_ns(1'760'000'008'000'000'000LL + 5'000'000LL * i);
  c.speed(10.0);
  c.running(i + 1 < kPerTopic);
  return c;
}
json Expected(const msg::SimClock& c) {
  return {{"sim_ns", c.sim_ns()},
          {"wall_ns", c.wall_ns()},
          {"speed", c.speed()},
          {"running", c.running()}};
}

// The node script writes 64-bit integers as strings, every other number as a JSON number.
void ExpectSame(const json& got, const json& want, const std::string& where) {
  if (want.is_object()) {
    ASSERT_TRUE(got.is_object()) << where << ": " << got.dump();
    EXPECT_EQ(got.size(), want.size()) << where << ": " << got.dump();
    for (const auto& [k, v] : want.items()) {
      ASSERT_TRUE(got.contains(k)) << where << ": no field " << k;
      ExpectSame(got[k], v, where + "." + k);
    }
  } else if (want.is_array()) {
    ASSERT_TRUE(got.is_array()) << where;
    ASSERT_EQ(got.size(), want.size()) << where;
    for (size_t i = 0; i < want.size(); ++i)
      ExpectSame(got[i], want[i], where + "[" + std::to_string(i) + "]");
  } else if (got.is_string() && (want.is_number_integer() || want.is_number_unsigned())) {
    EXPECT_EQ(got.get<std::string>(), want.dump()) << where;
  } else if (want.is_number()) {
    ASSERT_TRUE(got.is_number()) << where << ": " << got.dump();
    EXPECT_EQ(got.get<double>(), want.get<double>()) << where;  // exact: float widens exactly
  } else {
    EXPECT_EQ(got, want) << where;
  }
}

class RecordInterop : public ::testing::Test {
 protected:
  template <class T, class Make>
  void Publish(dds::Participant& p, HealthWatch& health, Make make) {
    writers_.push_back(std::make_shared<dds::Writer<T>>(p));  // alive to the end: counts only rise
    auto& w = *std::static_pointer_cast<dds::Writer<T>>(writers_.back());
    const double deadline = NowS() + 20;
    while (w.Matched() < 1 && NowS() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_GE(w.Matched(), 1) << dds::TopicTraits<T>::kName << ": the recorder never matched";
    // The writer seeing the recorder's reader is half of discovery: a best-effort reader drops
    // what arrives before it has matched the writer, so wait for the recorder's side too.
    const uint64_t want_matched = base_matched_ + writers_.size();
    ASSERT_TRUE(health.WaitFor(
        "record",
        [&](const auto& c) {
          return c.count("writers_matched") && c.at("writers_matched") >= want_matched;
        },
        20))
        << dds::TopicTraits<T>::kName << ": the recorder matched "
        << health.Get("record", "writers_matched") << " writers of " << want_matched;
    auto& list = expected_[dds::TopicTraits<T>::kName];
    const bool reliable =
        w.get()->get_qos().reliability().kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
    for (int i = 0; i < kPerTopic; ++i) {
      const T sample = make(i);
      ASSERT_TRUE(w.Write(sample));
      list.push_back(Expected(sample));
      // A reliable keep-last-1 writer (Plan, TargetEstimate...) replaces a sample the recorder
      // has not received yet: space those further apart, as a real publisher's are seconds apart.
      if (reliable) std::this_thread::sleep_for(std::chrono::milliseconds(30));
      // Best-effort topics: a few hundred samples a second, as a mission publishes them (a burst
      // of keyed samples can overrun a best-effort reader's receive queue).
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // Reliable topics: delivered before the next topic starts (best effort: the recorder's
    // reader keeps 4096, and counts below tell if anything was lost).
    w.get()->wait_for_acknowledgments({5, 0});
  }
  std::vector<std::shared_ptr<void>> writers_;
  uint64_t base_matched_ = 0;  // the recorder's own ServiceHealth writer
  std::map<std::string, std::vector<json>> expected_;
};

TEST_F(RecordInterop, NpmMcapReadersReadEveryRecordAndDecodeEveryFieldAsPublished) {
  const std::string node = FindNode();
  ASSERT_FALSE(node.empty()) << "Node.js is not installed (./deploy/test installs it)";
  const std::string interop = SourceDir() + "/tests/interop";
  ASSERT_TRUE(std::filesystem::exists(interop + "/node_modules/@mcap/core"))
      << "@mcap/core is not installed: run ./deploy/test, or `npm ci` in " << interop;

  const std::string dir = MakeTempDir("record_interop");
  const uint32_t domain = PrivateDomain();
  const std::string file = dir + "/interop.mcap";
  {
    std::ofstream f(dir + "/record.yaml");
    f << "node_id: 0\nhealth_period_s: 0.2\ndds:\n  domain_id: " << domain
      << "\nrecord:\n  output: " << file << "\n  chunk_kib: 8\n";  // small chunks: many of them
  }
  ServiceProcess recorder("record", dir + "/record.yaml");
  ASSERT_TRUE(recorder.Start()) << recorder.Log();

  dds::DdsOptions o;
  o.domain_id = domain;
  o.node_id = kNode;
  o.name = "record-interop-test";
  dds::Participant p(o);
  HealthWatch health(p);
  // The recorder records its own ServiceHealth: once it has, that writer is matched.
  ASSERT_TRUE(health.WaitFor(
      "record",
      [](const auto& c) {
        return c.count("writers_matched") && c.at("writers_matched") >= 1 &&
               c.count("messages_recorded") && c.at("messages_recorded") >= 1;
      },
      20))
      << recorder.Log();
  base_matched_ = health.Get("record", "writers_matched");
  Publish<msg::VehicleState>(p, health, MakeState);
  Publish<msg::Plan>(p, health, MakePlan);
  Publish<msg::MeasurementBatch>(p, health, MakeBatch);
  Publish<msg::ServiceHealth>(p, health, MakeHealth);
  Publish<msg::TargetEstimate>(p, health, MakeEstimate);
  Publish<msg::SimClock>(p, health, MakeClock);
  const uint64_t total = expected_.size() * kPerTopic;
  ASSERT_TRUE(health.WaitFor(
      "record",
      [&](const auto& c) {
        return c.count("messages_recorded") && c.at("messages_recorded") >= total;
      },
      20))
      << "recorded " << health.Get("record", "messages_recorded") << " of " << total;
  EXPECT_EQ(recorder.Stop(), 0) << recorder.Log();
  writers_.clear();  // before their participant

  // The npm readers.
  const std::string out = dir + "/decoded.json";
  Process script({node, interop + "/mcap_interop.mjs", "decode", file, out});
  auto rc = script.Wait(60);
  ASSERT_TRUE(rc.has_value()) << "node did not finish";
  ASSERT_EQ(*rc, 0) << script.Stderr();
  json d;
  std::ifstream(out) >> d;
  EXPECT_TRUE(d["data_crc_ok"].get<bool>());
  // The test's own ServiceHealth and the recorder's are recorded too (ServiceHealth is every
  // service's): count only what this test published.
  std::map<std::string, std::vector<json>> got;
  for (const auto& m : d["messages"]) {
    const std::string topic = m["topic"];
    if (topic == "ServiceHealth" &&
        m["fields"]["service"].get<std::string>().rfind("interop-", 0) != 0)
      continue;
    EXPECT_EQ(m["schema"].get<std::string>(), "meshsense::msg::" + topic);
    EXPECT_EQ(m["partition"].get<std::string>(), dds::FindTopic(topic)->per_node ? "n3" : "");
    got[topic].push_back(m["fields"]);
  }
  for (const auto& [topic, want] : expected_) {
    ASSERT_EQ(got[topic].size(), want.size()) << topic;
    for (size_t i = 0; i < want.size(); ++i)
      ExpectSame(got[topic][i], want[i], topic + "[" + std::to_string(i) + "]");
  }
  const uint64_t in_file = d["records"]["Message"].get<uint64_t>();
  EXPECT_GE(in_file, total);
  EXPECT_EQ(d["indexed_messages"].get<uint64_t>(), in_file);
  EXPECT_EQ(d["statistics"]["message_count"].get<std::string>(), std::to_string(in_file));
  EXPECT_GT(d["chunk_indexes"].get<int>(), 1);
  EXPECT_EQ(d["records"]["ChunkIndex"], d["chunk_indexes"]);
  EXPECT_EQ(d["summary_offsets"].size(), 4u);
  for (const auto& ch : d["channels"]) {
    EXPECT_EQ(ch["message_encoding"], "cdr");
    EXPECT_EQ(ch["schema_encoding"], "omgidl");
  }

  // Our reader agrees, and every payload deserialises with the generated type support.
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  mcap::Reader reader(bytes);
  uint64_t ours = 0;
  reader.ReadMessages([&](const mcap::MessageView& m) {
    ++ours;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(
        dds::FindTopic(m.channel->topic)->make_type());
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(m.data.size()));
    std::memcpy(payload.data, m.data.data(), m.data.size());
    payload.length = static_cast<uint32_t>(m.data.size());
    void* sample = type->createData();
    EXPECT_TRUE(type->deserialize(&payload, sample)) << m.channel->topic;
    type->deleteData(sample);
  });
  EXPECT_EQ(ours, in_file);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace meshsense::testing
