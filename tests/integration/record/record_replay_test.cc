// Replay determinism for field data: a real ingest + fusion run (the datapath harness: RSSI lines
// on a pseudo-terminal, a simulated flight) recorded by a real meshsense-record, then the
// recording's measurement topics replayed by meshsense-replay into a fresh fusion with no aircraft
// (no ingest) running. The fresh fusion must hold exactly the recorded measurements (its final
// batch estimate of every emitter uses the same count) and that estimate must equal the one
// recorded in the file, to 1e-6 m. That holds because fusion's batch estimate is a function of
// the measurements alone: the prior sits at the earliest measurement's position (not the first to
// arrive) and every solve ends with a polish to machine precision, so the solves that ran before
// (which depend on timing) do not show in the result.

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/dds/raw.h"
#include "common/mcap/reader.h"
#include "meshsense/msg/mesh.h"
#include "tests/integration/datapath/datapath_harness.h"

namespace meshsense::testing {
namespace {

using Counters = std::map<std::string, uint64_t>;

const std::vector<Emitter> kEmitters = {{11, 100.0, -50.0}, {12, 80.0, 160.0}};
constexpr uint64_t kLines = 1500;  // 7.5 s at 200 lines/s

// The aircraft's link monitor, as deployed: its node's Heartbeat twice a second. Fusion asks for
// the measurements after the highest it holds when it hears a node that sends nothing live, so a
// lost last RssiMeasurement (best effort) is backfilled as in flight; without a heartbeat nothing
// can show that it is missing.
class HeartbeatSender {
 public:
  HeartbeatSender(dds::Participant& p, uint32_t node) : writer_(p), node_(node) {
    thread_ = std::thread([this] { Run(); });
  }
  ~HeartbeatSender() {
    {
      std::lock_guard<std::mutex> l(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

 private:
  void Run() {
    std::unique_lock<std::mutex> l(mu_);
    for (uint32_t seq = 1; !stop_; ++seq) {
      msg::Heartbeat h;
      h.node_id(node_);
      h.seq(seq);
      h.stamp_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::system_clock::now().time_since_epoch())
                     .count());
      h.z_m(100);
      h.period_ms(500);
      writer_.Write(h);
      cv_.wait_for(l, std::chrono::milliseconds(500), [this] { return stop_; });
    }
  }

  dds::Writer<msg::Heartbeat> writer_;
  uint32_t node_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

uint64_t At(const Counters& c, const std::string& k) {
  auto it = c.find(k);
  return it == c.end() ? 0 : it->second;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The last batch TargetEstimate of each emitter in the recording (the most measurements).
std::map<uint32_t, msg::TargetEstimate> RecordedBatch(const std::string& bytes,
                                                      std::map<std::string, uint64_t>* counts) {
  std::map<uint32_t, msg::TargetEstimate> out;
  mcap::Reader r(bytes);
  msg::TargetEstimatePubSubType type;
  r.ReadMessages([&](const mcap::MessageView& m) {
    ++(*counts)[m.channel->topic];
    if (m.channel->topic != "TargetEstimate") return;
    eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<uint32_t>(m.data.size()));
    std::memcpy(p.data, m.data.data(), m.data.size());
    p.length = static_cast<uint32_t>(m.data.size());
    msg::TargetEstimate e;
    ASSERT_TRUE(type.deserialize(&p, &e));
    if (e.estimator() != msg::ESTIMATOR_BATCH) return;
    auto it = out.find(e.emitter_id());
    if (it == out.end() || e.measurements() >= it->second.measurements()) out[e.emitter_id()] = e;
  });
  return out;
}

// Waits for a batch estimate of every emitter using `want[id]` measurements.
bool WaitBatch(EstimateWatch& est, const std::map<uint32_t, uint64_t>& want, double timeout_s) {
  return est.WaitFor(
      [&](EstimateWatch& w) {
        for (const auto& [id, n] : want) {
          const auto b = w.Latest(id, msg::ESTIMATOR_BATCH);
          if (!b || b->measurements() != n) return false;
        }
        return true;
      },
      timeout_s);
}

TEST(record_replay, ReplayedMeasurementsIntoAFreshFusionGiveTheRecordedFinalBatchEstimate) {
  std::string file, dir;
  std::map<uint32_t, uint64_t> per_emitter;
  {
    Rig rig("record_replay");
    dir = rig.dir;
    file = dir + "/flight.mcap";
    {
      std::ofstream f(dir + "/record.yaml");
      f << "node_id: 0\nhealth_period_s: 0.2\ndds:\n  domain_id: " << rig.domain
        << "\nrecord:\n  output: " << file << "\n";
    }
    ServiceProcess recorder("record", dir + "/record.yaml");
    ASSERT_TRUE(recorder.Start()) << recorder.Log();
    HealthWatch health(*rig.participant);
    EstimateWatch est(*rig.participant);
    Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/200);
    flight.SetWriting(false);
    flight.Start(rig.device);
    ASSERT_TRUE(rig.fusion->Start()) << rig.fusion->Log();
    ASSERT_TRUE(rig.ingest->Start()) << rig.ingest->Log();
    ASSERT_TRUE(health.WaitFor(
        "ingest", [](const Counters& c) { return At(c, "vehicle_states") >= 2; }, 20));
    flight.SetWriting(true);
    ASSERT_TRUE(health.WaitFor(
        "ingest", [&](const Counters& c) { return At(c, "last_seq") >= kLines; }, 30));
    flight.SetWriting(false);
    dds::Participant aircraft(NodeOptions(rig.domain, 1));  // only node 1 may speak for node 1
    HeartbeatSender heartbeats(aircraft, 1);
    const uint64_t n = [&] {
      health.WaitFor(
          "ingest", [&](const Counters& c) { return At(c, "last_seq") >= flight.lines(); }, 10);
      return health.Get("ingest", "last_seq");
    }();
    ASSERT_TRUE(health.WaitFor(
        "fusion", [&](const Counters& c) { return At(c, "held") == n && At(c, "missing") == 0; },
        30))
        << rig.fusion->Log();
    // The heartbeats were heard: with nothing live, fusion asks for what may follow its highest.
    EXPECT_TRUE(health.WaitFor(
        "fusion", [](const Counters& c) { return At(c, "backfill_requests") >= 1; }, 15))
        << rig.fusion->Log();
    per_emitter = flight.lines_per_emitter();
    ASSERT_TRUE(WaitBatch(est, per_emitter, 30)) << rig.fusion->Log();
    flight.Stop();
    EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
    EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
    // Publishers gone: the recorder has it all once its count stops moving (bounded).
    uint64_t last = 0;
    for (int i = 0; i < 50; ++i) {
      const uint64_t v = At(health.Fresh("record", 2), "messages_recorded");
      if (v >= n && v == last) break;
      last = v;
    }
    EXPECT_GE(last, n);
    EXPECT_EQ(recorder.Stop(), 0) << recorder.Log();
  }

  const std::string bytes = ReadFile(file);
  std::map<std::string, uint64_t> counts;
  const auto recorded = RecordedBatch(bytes, &counts);
  for (const auto& [topic, c] : counts) std::printf("recorded %-18s %6lu\n", topic.c_str(), c);
  ASSERT_EQ(recorded.size(), kEmitters.size());
  for (const auto& [id, e] : recorded) ASSERT_EQ(e.measurements(), per_emitter[id]) << id;

  // A fresh fusion (new journal), the measurement topics replayed at four times the recorded pace.
  Rig fresh("record_replay_fresh");
  HealthWatch health(*fresh.participant);
  EstimateWatch est(*fresh.participant);
  ASSERT_TRUE(fresh.fusion->Start()) << fresh.fusion->Log();
  {
    std::ofstream f(fresh.dir + "/replay.yaml");
    f << "node_id: 0\nhealth_period_s: 0.2\ndds:\n  domain_id: " << fresh.domain << "\n";
  }
  Process replay({BinDir() + "/meshsense-replay", file, "--config", fresh.dir + "/replay.yaml",
                  "--topics", "RssiMeasurement,MeasurementBatch", "--speed", "4"});
  const auto rc = replay.Wait(40);
  ASSERT_TRUE(rc.has_value()) << "replay did not finish\n" << replay.Stderr();
  EXPECT_EQ(*rc, 0) << replay.Stderr();
  std::map<uint32_t, uint64_t> want;
  for (const auto& [id, e] : recorded) want[id] = e.measurements();
  ASSERT_TRUE(WaitBatch(est, want, 30)) << fresh.fusion->Log();
  for (const auto& [id, r] : recorded) {
    const auto b = est.Latest(id, msg::ESTIMATOR_BATCH);
    ASSERT_TRUE(b);
    const double d = std::hypot(b->mean()[0] - r.mean()[0], b->mean()[1] - r.mean()[1]);
    std::printf("emitter %u: recorded batch (%.6f, %.6f), replayed (%.6f, %.6f), %.3g m apart\n",
                id, r.mean()[0], r.mean()[1], b->mean()[0], b->mean()[1], d);
    EXPECT_EQ(b->measurements(), r.measurements()) << "emitter " << id;
    EXPECT_LT(d, 1e-6) << "emitter " << id;
  }
  EXPECT_EQ(fresh.fusion->Stop(), 0) << fresh.fusion->Log();
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(fresh.dir);
}

}  // namespace
}  // namespace meshsense::testing
