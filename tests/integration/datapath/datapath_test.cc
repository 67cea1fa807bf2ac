// Data-path integration tests (issue 5): real meshsense-ingest and meshsense-fusion processes
// over real DDS, a pseudo-terminal as the RF receiver, simulated poses. Suites are named after
// what they exercise (ingest, fusion, backfill) so `ctest -R '(ingest|fusion|backfill)'` finds
// them. Every wait is bounded and ends on an event (ServiceHealth counters, TargetEstimate
// samples); the one deliberate sleep is the "fusion stopped for 10 s" condition itself.

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/receiver/line.h"
#include "tests/integration/datapath/datapath_harness.h"

namespace meshsense::testing {
namespace {

// Within about 250 m of where the aircraft starts, (250, 0): the live filter starts there with the
// thesis's P0 (141 m standard deviation in x and y).
const std::vector<Emitter> kEmitters = {{11, 100.0, -50.0}, {12, 80.0, 160.0}};

// Every (vehicle 1, seq) in 1..n exactly once in a fusion journal; returns a description of what
// is wrong, empty when all is well.
std::string CheckExactlyOnce(const std::vector<io::SampleRecord>& records, uint64_t n) {
  std::map<uint64_t, int> seen;
  for (const auto& r : records) {
    if (r.vehicle_id != 1) return "a record of vehicle " + std::to_string(r.vehicle_id);
    ++seen[r.seq];
  }
  std::ostringstream os;
  uint64_t missing = 0, dup = 0;
  for (uint64_t s = 1; s <= n; ++s) {
    auto it = seen.find(s);
    if (it == seen.end())
      ++missing;
    else if (it->second > 1)
      ++dup;
  }
  const uint64_t beyond = seen.empty() ? 0 : (seen.rbegin()->first > n ? 1 : 0);
  if (missing || dup || beyond)
    os << missing << " seqs missing, " << dup << " duplicated, beyond " << n << ": " << beyond;
  return os.str();
}

// Waits until the flight's lines are all journalled by ingest and held by fusion.
void WaitAllHeld(Rig& rig, HealthWatch& health, Flight& flight, uint64_t* n) {
  ASSERT_TRUE(health.WaitFor(
      "ingest", [&](const Counters& c) { return At(c, "last_seq") >= flight.lines(); }, 20))
      << "ingest journalled " << health.Get("ingest", "last_seq") << " of " << flight.lines()
      << " lines\n"
      << rig.ingest->Log();
  *n = health.Get("ingest", "last_seq");
  ASSERT_TRUE(health.WaitFor(
      "fusion", [&](const Counters& c) { return At(c, "held") == *n && At(c, "missing") == 0; },
      40))
      << "fusion holds " << health.Get("fusion", "held") << " of " << *n << ", missing "
      << health.Get("fusion", "missing") << "\n"
      << rig.fusion->Log();
}

// The batch estimates of every emitter include all of its measurements.
void WaitBatchUsesAll(Rig& rig, EstimateWatch& est,
                      const std::map<uint32_t, uint64_t>& per_emitter) {
  const bool ok = est.WaitFor(
      [&](EstimateWatch& w) {
        for (const auto& [id, n] : per_emitter) {
          const auto b = w.Latest(id, msg::ESTIMATOR_BATCH);
          if (!b || b->measurements() != n) return false;
        }
        return true;
      },
      30);
  for (const auto& [id, n] : per_emitter) {
    const auto b = est.Latest(id, msg::ESTIMATOR_BATCH);
    EXPECT_TRUE(ok && b) << "emitter " << id << "\n" << rig.fusion->Log();
    if (b) {
      EXPECT_EQ(b->measurements(), n) << "emitter " << id;
    }
  }
}

// Starts fusion, ingest and the flight; lines flow once ingest has poses.
void StartAll(Rig& rig, Flight& flight, HealthWatch& health) {
  flight.SetWriting(false);
  flight.Start(rig.device);
  ASSERT_TRUE(rig.fusion->Start()) << rig.fusion->Log();
  ASSERT_TRUE(rig.ingest->Start()) << rig.ingest->Log();
  ASSERT_TRUE(health.WaitFor(
      "ingest", [](const Counters& c) { return At(c, "vehicle_states") >= 2; }, 20))
      << rig.ingest->Log();
  flight.SetWriting(true);
}

TEST(ingest_to_fusion, LinesOnAPseudoTerminalEndInConvergingEstimates) {
  Rig rig("conv");
  HealthWatch health(*rig.participant);
  EstimateWatch est(*rig.participant);
  Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/200);
  StartAll(rig, flight, health);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "fused_live") >= 2400; }, 60))
      << rig.fusion->Log() << rig.ingest->Log();
  flight.SetWriting(false);
  uint64_t n = 0;
  WaitAllHeld(rig, health, flight, &n);
  WaitBatchUsesAll(rig, est, flight.lines_per_emitter());
  for (const auto& e : kEmitters) {
    const auto hist = est.History(e.id);
    ASSERT_GE(hist.size(), 10u) << "emitter " << e.id;
    const auto ukf = est.Latest(e.id, msg::ESTIMATOR_UKF);
    const auto batch = est.Latest(e.id, msg::ESTIMATOR_BATCH);
    ASSERT_TRUE(ukf && batch);
    const double first = PositionError(hist.front(), e), last = PositionError(*ukf, e);
    const double b = PositionError(*batch, e);
    std::printf("emitter %u: UKF error %.1f m -> %.1f m over %zu estimates, batch %.1f m (%llu)\n",
                e.id, first, last, hist.size(), b,
                static_cast<unsigned long long>(batch->measurements()));
    EXPECT_LT(last, 40.0) << "emitter " << e.id;
    EXPECT_LT(last, first / 2) << "emitter " << e.id;
    EXPECT_LT(b, 25.0) << "emitter " << e.id;
    // The batch covariance is consistent with its error (2-D position, 3 sigma).
    const double sxx = batch->covariance()[0], syy = batch->covariance()[5];
    EXPECT_LT(b, 3.0 * std::sqrt(sxx + syy) + 5.0);
    EXPECT_EQ(ukf->estimator(), msg::ESTIMATOR_UKF);
    EXPECT_EQ(batch->late(), 0u);
  }
  const Counters f = health.Fresh("fusion");
  EXPECT_EQ(At(f, "duplicates"), 0u);
  EXPECT_EQ(At(f, "no_pose"), 0u);
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
}

TEST(backfill, FusionStoppedTenSecondsThenRestartedHoldsEveryMeasurementOnce) {
  Rig rig("stop10");
  HealthWatch health(*rig.participant);
  EstimateWatch est(*rig.participant);
  Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/50);
  StartAll(rig, flight, health);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "fused_live") >= 100; }, 30));
  ASSERT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  const uint64_t at_stop = flight.lines();
  std::this_thread::sleep_for(std::chrono::seconds(10));  // the condition under test
  const uint64_t during = flight.lines() - at_stop;
  ASSERT_TRUE(rig.fusion->Start()) << rig.fusion->Log();
  const Counters first = health.Fresh("fusion");
  EXPECT_GT(At(first, "replayed"), 90u) << "resumed from its journal";
  // Live again for a while, then the aircraft stops sending.
  const uint64_t live_before = At(first, "live");
  ASSERT_TRUE(health.WaitFor(
      "fusion", [&](const Counters& c) { return At(c, "live") >= live_before + 150; }, 30));
  flight.SetWriting(false);
  uint64_t n = 0;
  WaitAllHeld(rig, health, flight, &n);
  EXPECT_EQ(n, flight.lines());
  WaitBatchUsesAll(rig, est, flight.lines_per_emitter());
  uint64_t late = 0;
  for (const auto& e : kEmitters)
    if (const auto b = est.Latest(e.id, msg::ESTIMATOR_BATCH)) late += b->late();
  const Counters in = health.Fresh("ingest");
  std::printf(
      "%llu lines, %llu while fusion was down; backfill sent %llu samples in %llu "
      "requests, batch counts %llu late\n",
      static_cast<unsigned long long>(n), static_cast<unsigned long long>(during),
      static_cast<unsigned long long>(At(in, "backfill_samples")),
      static_cast<unsigned long long>(At(in, "backfill_requests")),
      static_cast<unsigned long long>(late));
  EXPECT_GE(late, during);
  // It asked for the gap, not for everything again: at most what it did not hold after the
  // replay (plus one chunk of slack).
  EXPECT_GE(At(in, "backfill_samples"), during);
  EXPECT_LE(At(in, "backfill_samples"), n - At(first, "replayed") + 24);
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
  EXPECT_EQ(CheckExactlyOnce(ReadJournal(rig.fusion_journal, io::kFusionJournal), n), "");
}

TEST(fusion_crash, SigkillMidRunResumesFromItsJournalNoDuplicatesNothingMissing) {
  Rig rig("fkill");
  HealthWatch health(*rig.participant);
  EstimateWatch est(*rig.participant);
  Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/200);
  StartAll(rig, flight, health);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "fused_live") >= 600; }, 30));
  rig.fusion->Kill();  // mid-run: samples arrive, the journal is being written
  const uint64_t at_kill = flight.lines();
  ASSERT_TRUE(rig.fusion->Start()) << rig.fusion->Log();
  const Counters first = health.Fresh("fusion");
  EXPECT_GE(At(first, "replayed"), 500u);
  ASSERT_TRUE(health.WaitFor(
      "ingest", [&](const Counters& c) { return At(c, "last_seq") >= at_kill + 400; }, 30));
  flight.SetWriting(false);
  uint64_t n = 0;
  WaitAllHeld(rig, health, flight, &n);
  WaitBatchUsesAll(rig, est, flight.lines_per_emitter());
  const Counters in = health.Fresh("ingest");
  std::printf("%llu lines; fusion replayed %llu after SIGKILL; backfill sent %llu samples\n",
              static_cast<unsigned long long>(n),
              static_cast<unsigned long long>(At(first, "replayed")),
              static_cast<unsigned long long>(At(in, "backfill_samples")));
  EXPECT_LT(At(in, "backfill_samples"), n / 2) << "asked for everything again";
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
  EXPECT_EQ(CheckExactlyOnce(ReadJournal(rig.fusion_journal, io::kFusionJournal), n), "");
}

TEST(ingest_crash, SigkillMidWriteJournalRecoversAndNothingAcknowledgedIsLost) {
  Rig rig("ikill");
  HealthWatch health(*rig.participant);
  EstimateWatch est(*rig.participant);
  Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/1000);
  StartAll(rig, flight, health);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "held") >= 1500; }, 30));
  rig.ingest->Kill();  // lines are streaming in at 1 kHz: mid-write
  flight.SetWriting(false);
  // A tear as a crash during write(2) can leave it: half a record at the end.
  const auto before = std::filesystem::file_size(rig.ingest_journal);
  {
    std::ofstream f(rig.ingest_journal, std::ios::app | std::ios::binary);
    const char torn[30] = {'\xA5', '\x5A', '\x40', '\x00', '\x12', '\x34'};
    f.write(torn, sizeof(torn));
  }
  ASSERT_TRUE(rig.ingest->Start()) << rig.ingest->Log();
  const Counters after = health.Fresh("ingest");
  EXPECT_EQ(At(after, "journal_torn_bytes"), 30u);
  EXPECT_EQ(std::filesystem::file_size(rig.ingest_journal) >= before, true);
  const uint64_t recovered = At(after, "journal_records");
  EXPECT_GE(recovered, 1500u);
  flight.SetWriting(true);
  ASSERT_TRUE(health.WaitFor(
      "ingest", [&](const Counters& c) { return At(c, "last_seq") >= recovered + 500; }, 30));
  flight.SetWriting(false);
  // Every line written after the restart reaches the journal; lines the killed process had read
  // but not yet journalled were never acknowledged (never published). Wait for a quiet journal.
  const uint64_t written = flight.lines();
  uint64_t n = 0;
  for (int i = 0; i < 50; ++i) {
    const Counters c = health.Fresh("ingest");
    if (At(c, "last_seq") == n) break;
    n = At(c, "last_seq");
  }
  EXPECT_LE(n, written);
  ASSERT_TRUE(health.WaitFor(
      "fusion", [&](const Counters& c) { return At(c, "held") == n && At(c, "missing") == 0; }, 40))
      << "fusion holds " << health.Get("fusion", "held") << " of " << n << "\n"
      << rig.fusion->Log();
  std::printf("%llu lines written, %llu journalled (%llu recovered after SIGKILL)\n",
              static_cast<unsigned long long>(written), static_cast<unsigned long long>(n),
              static_cast<unsigned long long>(recovered));
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
  const auto ing = ReadJournal(rig.ingest_journal, io::kIngestJournal);
  const auto fus = ReadJournal(rig.fusion_journal, io::kFusionJournal);
  ASSERT_EQ(ing.size(), n);
  for (uint64_t i = 0; i < ing.size(); ++i) ASSERT_EQ(ing[i].seq, i + 1) << "seq reused or skipped";
  EXPECT_EQ(CheckExactlyOnce(fus, n), "");
  // What fusion holds is what the aircraft journalled, field by field.
  for (const auto& f : fus) {
    ASSERT_GE(f.seq, 1u);
    ASSERT_LE(f.seq, ing.size());
    const auto& i = ing[f.seq - 1];
    EXPECT_EQ(f.emitter_id, i.emitter_id);
    EXPECT_EQ(f.stamp_ns, i.stamp_ns);
    EXPECT_EQ(f.rssi_dbm, i.rssi_dbm);
    EXPECT_EQ(f.x_m, i.x_m);
    EXPECT_EQ(f.flags, i.flags);
  }
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ingest_input, MalformedLinesAndSamplesAreRejectedCountedAndSurvived) {
  Rig rig("corpus");
  HealthWatch health(*rig.participant);
  Flight flight(*rig.participant, 1, kEmitters, /*line_rate_hz=*/10);
  StartAll(rig, flight, health);
  flight.SetWriting(false);
  // The corpus, then seeded random bytes with line breaks.
  std::string stream;
  for (const auto& entry :
       std::filesystem::directory_iterator(SourceDir() + "/tests/corpus/receiver"))
    if (entry.path().extension() == ".txt") stream += ReadBytes(entry.path().string());
  std::mt19937 rng(2024);
  for (int i = 0; i < 32768; ++i) {
    const int r = static_cast<int>(rng() % 300);
    stream += r >= 256 ? '\n' : static_cast<char>(r);
  }
  stream += "\n";
  // What the parser says about the same bytes, with ingest's settings.
  receiver::ParserOptions po;
  po.macs = {{0x0a1b2c3d4e5full, 77}};
  receiver::LineParser parser(po);
  receiver::LineFramer framer(80);
  std::map<std::string, uint64_t> expect;
  uint64_t valid = 0;
  framer.Feed(
      stream.data(), stream.size(),
      [&](std::string_view l) {
        receiver::Reading r;
        const auto e = parser.Parse(l, &r);
        if (e == receiver::LineError::kNone)
          ++valid;
        else
          ++expect[receiver::LineErrorName(e)];
      },
      [&](receiver::LineError e) { ++expect[receiver::LineErrorName(e)]; });
  for (size_t i = 0; i < stream.size(); i += 512) flight.WriteRaw(stream.substr(i, 512));
  // A partial line, then the device goes away and comes back.
  flight.WriteRaw("17,1");
  ASSERT_TRUE(health.WaitFor(
      "ingest", [&](const Counters& c) { return At(c, "measurements") >= valid; }, 20));
  flight.Unplug();
  ASSERT_TRUE(health.WaitFor(
      "ingest", [](const Counters& c) { return At(c, "device_lost") >= 1; }, 10));
  flight.Replug();
  ASSERT_TRUE(health.WaitFor(
      "ingest", [](const Counters& c) { return At(c, "device_opens") >= 2; }, 10))
      << rig.ingest->Log();
  flight.WriteRaw("17,143\n");
  ++expect["rx_partial"];
  ASSERT_TRUE(health.WaitFor(
      "ingest", [&](const Counters& c) { return At(c, "measurements") == valid + 1; }, 10));
  const Counters c = health.Fresh("ingest");
  for (size_t k = 1; k < receiver::kLineErrorKinds; ++k) {
    const std::string name = receiver::LineErrorName(static_cast<receiver::LineError>(k));
    EXPECT_EQ(At(c, name), expect[name]) << name;
  }
  EXPECT_GT(At(c, "device_open_failed"), 0u) << "reopened with backoff while it was gone";
  EXPECT_TRUE(rig.ingest->Running());

  // Malformed samples straight to fusion, as a misbehaving aircraft 5 would send them.
  dds::Writer<msg::RssiMeasurement> w(*rig.participant, dds::EndpointOptions::AsNode(5));
  ASSERT_TRUE(health.WaitFor(
      "fusion", [](const Counters& c) { return At(c, "held") >= 1; }, 20));
  const int64_t now = WallNowNs();
  uint64_t seq = 0;
  auto sample = [&](uint32_t vehicle = 5) {
    msg::RssiMeasurement m;
    m.vehicle_id(vehicle);
    m.node_id(vehicle);
    m.sample().seq(++seq);
    m.sample().stamp_ns(now);
    m.sample().emitter_id(11);
    m.sample().rssi_dbm(-80);
    m.sample().pose().x_m(10);
    m.sample().pose().z_m(100);
    m.sample().flags(0x03);
    return m;
  };
  std::vector<msg::RssiMeasurement> bad;
  bad.push_back(sample());  // a good one
  bad.push_back(sample());
  bad.back().sample().rssi_dbm(NAN);
  bad.push_back(sample());
  bad.back().sample().rssi_dbm(-INFINITY);
  bad.push_back(sample());
  bad.back().sample().stamp_ns(now + 3600'000'000'000LL);
  bad.push_back(sample());
  bad.back().sample().pose().z_m(-1e6);
  bad.push_back(sample());
  bad.back().sample().pose().y_m(NAN);
  bad.push_back(sample());
  bad.back().sample().emitter_id(1u << 30);
  bad.push_back(sample(999));  // vehicle 999 from aircraft 5's writer: foreign
  bad.push_back(sample());
  bad.back().sample().seq(0);
  for (const auto& m : bad) {
    w.Write(m);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // best effort: do not overrun
  }
  ASSERT_TRUE(health.WaitFor(
      "fusion",
      [](const Counters& c) {
        return At(c, "bad_rssi") == 2 && At(c, "bad_stamp") == 1 && At(c, "bad_pose") == 2 &&
               At(c, "unknown_emitter") == 1 && At(c, "rejected_foreign") == 1 &&
               At(c, "rejected_measurement_seq") == 1;
      },
      20))
      << "fusion counters: bad_rssi " << health.Get("fusion", "bad_rssi") << ", bad_stamp "
      << health.Get("fusion", "bad_stamp") << ", bad_pose " << health.Get("fusion", "bad_pose")
      << ", unknown_emitter " << health.Get("fusion", "unknown_emitter") << ", rejected_foreign "
      << health.Get("fusion", "rejected_foreign") << ", rejected_measurement_seq "
      << health.Get("fusion", "rejected_measurement_seq");
  EXPECT_TRUE(rig.fusion->Running());
  EXPECT_EQ(rig.fusion->Stop(), 0) << rig.fusion->Log();
  EXPECT_EQ(rig.ingest->Stop(), 0) << rig.ingest->Log();
}

}  // namespace
}  // namespace meshsense::testing
