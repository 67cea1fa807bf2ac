#include "services/ingest/ingest_core.h"
#include "tests/support/temp_dir.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

namespace meshsense::ingest {
namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000 * kS;

std::string TempJournal() { return testing::MakeTempDir("ic") + "/ingest.journal"; }

IngestOptions Options(const std::string& journal) {
  IngestOptions o;
  o.vehicle_id = 2;
  o.node_id = 2;
  o.journal.path = journal;
  o.journal.sync_interval_s = 0.05;
  o.parser.macs = {{0x0a1b2c3d4e5full, 77}};
  o.backfill_rate_hz = 1000;
  return o;
}

msg::VehicleState Vs(int64_t t, double x, uint32_t vid = 2) {
  msg::VehicleState v;
  v.vehicle_id(vid);
  v.stamp_ns(t);
  v.x_m(x);
  v.y_m(0);
  v.z_m(100);
  return v;
}

void Feed(IngestCore& c, const std::string& bytes, int64_t t,
          std::vector<msg::RssiMeasurement>* out) {
  c.OnBytes(bytes.data(), bytes.size(), t, out);
}

TEST(IngestCore, StampsPosesSeqsAndJournalsBeforeReturning) {
  Health h;
  const std::string path = TempJournal();
  std::vector<msg::RssiMeasurement> out;
  {
    IngestCore c(Options(path), h);
    c.OnVehicleState(Vs(kT0, 0));
    c.OnVehicleState(Vs(kT0 + kS / 10, 10));
    c.OnVehicleState(Vs(kT0, 999, /*vid=*/3));  // another aircraft: ignored
    Feed(c, "17,143\r\n0a:1b:2c:3d:4e:5f,-60\n17,", kT0 + kS / 20, &out);
    ASSERT_EQ(out.size(), 2u);
    EXPECT_EQ(out[0].vehicle_id(), 2u);
    EXPECT_EQ(out[0].sample().seq(), 1u);
    EXPECT_EQ(out[1].sample().seq(), 2u);
    EXPECT_EQ(out[0].sample().emitter_id(), 17u);
    EXPECT_FLOAT_EQ(out[0].sample().rssi_dbm(), static_cast<float>(0.51 * 143 - 123.1));
    EXPECT_EQ(out[1].sample().emitter_id(), 77u);
    EXPECT_EQ(out[0].sample().stamp_ns(), kT0 + kS / 20);
    EXPECT_DOUBLE_EQ(out[0].sample().pose().x_m(), 5.0);
    EXPECT_EQ(out[0].sample().flags(), kFlagPoseValid | kFlag433);
    EXPECT_EQ(out[1].sample().flags(), kFlagPoseValid | kFlagWifi);
    // The rest of the split line arrives later; a pose is too far away by then.
    Feed(c, "150\n", kT0 + 5 * kS, &out);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].sample().seq(), 3u);
    EXPECT_EQ(out[0].sample().flags() & kFlagPoseValid, 0);
    EXPECT_EQ(h.Value("no_pose"), 1u);
    EXPECT_EQ(h.Value("measurements"), 3u);
  }
  // Reopen: the seq continues after the journal's last.
  Health h2;
  IngestCore c(Options(path), h2);
  EXPECT_EQ(c.last_seq(), 3u);
  EXPECT_EQ(h2.Value("journal_records"), 3u);
  Feed(c, "1,1\n", kT0 + 6 * kS, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].sample().seq(), 4u);
}

TEST(IngestCore, BadLinesAreCountedByKindAndDropped) {
  Health h;
  IngestCore c(Options(TempJournal()), h);
  std::vector<msg::RssiMeasurement> out;
  Feed(c,
       "abc,1\n17,300\n\x01\x02\n1,2,3\n\n00:00:00:00:00:01,-50\n" + std::string(200, '9') + "\n",
       kT0, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(h.Value("rx_non_numeric"), 1u);
  EXPECT_EQ(h.Value("rx_out_of_range"), 1u);
  EXPECT_EQ(h.Value("rx_garbage"), 1u);
  EXPECT_EQ(h.Value("rx_format"), 1u);
  EXPECT_EQ(h.Value("rx_empty"), 1u);
  EXPECT_EQ(h.Value("rx_unknown_mac"), 1u);
  EXPECT_EQ(h.Value("rx_overlong"), 1u);
  Feed(c, "17,1", kT0, &out);
  c.OnDeviceLost();
  EXPECT_EQ(h.Value("rx_partial"), 1u);
  Feed(c, "43\n", kT0, &out);  // not glued to the partial line before the loss
  EXPECT_EQ(h.Value("rx_format"), 2u);
  EXPECT_EQ(c.last_seq(), 0u);
}

msg::BackfillRequest Request(uint32_t id, std::vector<std::pair<uint64_t, uint64_t>> ranges) {
  msg::BackfillRequest r;
  r.vehicle_id(2);
  r.request_id(id);
  r.stamp_ns(id * 1000);
  for (auto [a, b] : ranges) {
    msg::SeqRange s;
    s.first(a);
    s.last(b);
    r.missing().push_back(s);
  }
  return r;
}

TEST(IngestCore, BackfillAnswersFromTheJournalInChunksAtTheConfiguredRate) {
  Health h;
  IngestCore c(Options(TempJournal()), h);
  std::vector<msg::RssiMeasurement> out;
  std::string lines;
  for (int i = 0; i < 100; ++i) lines += std::to_string(i % 5) + "," + std::to_string(i) + "\n";
  Feed(c, lines, kT0, &out);
  ASSERT_EQ(c.last_seq(), 100u);
  c.OnBackfillRequest(Request(1, {{3, 10}, {50, 80}, {95, 200}}));
  msg::MeasurementBatch b;
  std::vector<uint64_t> seqs;
  int64_t now = 1 * kS;
  int chunks = 0;
  bool last = false;
  // At 1000 samples/s a 24-sample chunk needs 24 ms of tokens: over 50 ms, at most ~3 chunks.
  for (int64_t t = now; t <= now + 50'000'000; t += 1'000'000)
    while (c.NextBackfillChunk(t, 0, &b)) {
      EXPECT_EQ(b.request_id(), 1u);
      EXPECT_EQ(b.chunk(), static_cast<uint32_t>(chunks));
      ++chunks;
      for (const auto& s : b.samples()) {
        seqs.push_back(s.seq());
        EXPECT_EQ(s.emitter_id(), (s.seq() - 1) % 5);
        EXPECT_EQ(s.flags() & kFlagLost, 0);
      }
      last = b.last();
    }
  EXPECT_LE(chunks, 4);
  for (int64_t t = now + 51'000'000; !last && t < now + 10 * kS; t += 1'000'000)
    while (c.NextBackfillChunk(t, 0, &b)) {
      for (const auto& s : b.samples()) seqs.push_back(s.seq());
      last = b.last();
    }
  ASSERT_TRUE(last);
  std::vector<uint64_t> want;
  for (uint64_t s = 3; s <= 10; ++s) want.push_back(s);
  for (uint64_t s = 50; s <= 80; ++s) want.push_back(s);
  for (uint64_t s = 95; s <= 100; ++s) want.push_back(s);
  EXPECT_EQ(seqs, want);
  EXPECT_FALSE(c.backfill_active());
  // The same request again (re-delivered): ignored. Another vehicle's: ignored.
  c.OnBackfillRequest(Request(1, {{3, 10}}));
  EXPECT_FALSE(c.backfill_active());
  auto other = Request(2, {{1, 2}});
  other.vehicle_id(9);
  c.OnBackfillRequest(other);
  EXPECT_FALSE(c.backfill_active());
}

TEST(IngestCore, NewRequestSupersedesAndEmptyAnswerStillEnds) {
  Health h;
  IngestCore c(Options(TempJournal()), h);
  std::vector<msg::RssiMeasurement> out;
  Feed(c, "1,1\n1,2\n1,3\n", kT0, &out);
  c.OnBackfillRequest(Request(1, {{1, 3}}));
  c.OnBackfillRequest(Request(2, {{500, 600}}));  // nothing this vehicle ever measured
  msg::MeasurementBatch b;
  ASSERT_TRUE(c.NextBackfillChunk(kS, 0, &b));
  EXPECT_EQ(b.request_id(), 2u);
  EXPECT_TRUE(b.last());
  EXPECT_TRUE(b.samples().empty());
}

TEST(IngestCore, IncludeNewerAnswersEverythingAfterTheHighestSeen) {
  Health h;
  IngestCore c(Options(TempJournal()), h);
  std::vector<msg::RssiMeasurement> out;
  std::string lines;
  for (int i = 0; i < 30; ++i) lines += "1," + std::to_string(100 + i) + "\n";
  Feed(c, lines, kT0, &out);
  auto r = Request(1, {{2, 3}});
  r.highest_seen(25);
  r.include_newer(true);
  c.OnBackfillRequest(r);
  msg::MeasurementBatch b;
  std::vector<uint64_t> seqs;
  bool last = false;
  for (int64_t t = kS; !last && t < 20 * kS; t += kS / 10)
    while (c.NextBackfillChunk(t, 0, &b)) {
      for (const auto& s : b.samples()) seqs.push_back(s.seq());
      last = b.last();
    }
  ASSERT_TRUE(last);
  EXPECT_EQ(seqs, (std::vector<uint64_t>{2, 3, 26, 27, 28, 29, 30}));
}

// Collects a whole backfill answer (at the configured rate, simulated time).
std::vector<msg::RssiSample> Answer(IngestCore& c) {
  std::vector<msg::RssiSample> got;
  msg::MeasurementBatch b;
  bool last = false;
  for (int64_t t = kS; !last && t < 100 * kS; t += kS / 100)
    while (c.NextBackfillChunk(t, 0, &b)) {
      for (const auto& s : b.samples()) got.push_back(s);
      last = b.last();
    }
  EXPECT_TRUE(last);
  return got;
}

// The journal rotates every ten records and keeps three segments (docs/datapath.md, "Journal
// format"): the index holds only the retained seqs, a restart continues after the highest one
// although the oldest segments are gone, and backfill serves the retained seqs and tombstones
// (counted as expired) for the deleted ones.
TEST(IngestCore, RotatedJournalBoundsTheIndexContinuesSeqsAndBackfillsOnlyWhatIsRetained) {
  const std::string path = TempJournal();
  IngestOptions o = Options(path);
  o.journal.segment_bytes = io::Journal::kFileHeader + 10 * io::Journal::RecordBytes(64);
  o.journal.retain_segments = 3;
  std::vector<msg::RssiMeasurement> out;
  {
    Health h;
    IngestCore c(o, h);
    for (int batch = 0; batch < 11; ++batch) {
      std::string lines;
      for (int i = 0; i < 5; ++i) lines += "3," + std::to_string(100 + batch) + "\n";
      Feed(c, lines, kT0 + batch * kS, &out);
    }
    EXPECT_EQ(c.last_seq(), 55u);
    // Segments 3, 4 and 5 are left: seqs 31..55.
    EXPECT_EQ(c.first_seq(), 31u);
    EXPECT_EQ(h.Value("first_seq"), 31u);
    EXPECT_EQ(h.Value("journal_segments"), 3u);
    EXPECT_EQ(h.Value("journal_rotations"), 5u);
    EXPECT_EQ(h.Value("journal_deleted_segments"), 3u);
    msg::RssiSample s;
    EXPECT_FALSE(c.ReadSample(30, &s));
    ASSERT_TRUE(c.ReadSample(31, &s));
    EXPECT_EQ(s.seq(), 31u);
  }
  Health h;
  IngestCore c(o, h);
  EXPECT_EQ(c.last_seq(), 55u);
  EXPECT_EQ(c.first_seq(), 31u);
  EXPECT_EQ(h.Value("journal_records"), 25u);
  Feed(c, "3,99\n", kT0 + 20 * kS, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].sample().seq(), 56u);

  c.OnBackfillRequest(Request(1, {{1, 56}}));
  const auto got = Answer(c);
  ASSERT_EQ(got.size(), 56u);
  // Retained data first (seq order), then the expired seqs as tombstones.
  for (uint64_t i = 0; i < 26; ++i) {
    EXPECT_EQ(got[i].seq(), 31 + i);
    EXPECT_EQ(got[i].flags() & kFlagLost, 0) << got[i].seq();
    EXPECT_EQ(got[i].emitter_id(), 3u);
  }
  for (uint64_t i = 26; i < 56; ++i) {
    EXPECT_EQ(got[i].seq(), i - 25);
    EXPECT_EQ(got[i].flags(), kFlagLost) << got[i].seq();
  }
  EXPECT_EQ(h.Value("backfill_expired"), 30u);
  EXPECT_EQ(h.Value("backfill_lost"), 0u);

  // More measurements rotate again: the index drops the next segment's seqs as it goes.
  std::string lines;
  for (int i = 0; i < 10; ++i) lines += "3,50\n";
  Feed(c, lines, kT0 + 21 * kS, &out);
  EXPECT_EQ(c.last_seq(), 66u);
  EXPECT_EQ(c.first_seq(), 41u);
  EXPECT_EQ(h.Value("journal_deleted_segments"), 1u);
  c.OnBackfillRequest(Request(2, {{39, 42}}));
  const auto again = Answer(c);
  ASSERT_EQ(again.size(), 4u);
  EXPECT_EQ(again[0].seq(), 41u);
  EXPECT_EQ(again[1].seq(), 42u);
  EXPECT_EQ(again[2].seq(), 39u);
  EXPECT_EQ(again[2].flags(), kFlagLost);
  EXPECT_EQ(h.Value("backfill_expired"), 32u);
}

// Without deletions a seq missing from the journal is lost, not expired, as before segments.
TEST(IngestCore, UnreadableSeqInAJournalThatNeverDeletedIsLostNotExpired) {
  const std::string path = TempJournal();
  {
    Health h;
    IngestCore c(Options(path), h);
    std::vector<msg::RssiMeasurement> out;
    Feed(c, "1,1\n1,2\n1,3\n", kT0, &out);
  }
  // Corrupt the first record's payload: recovery skips it, seq 1 is not in the journal.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(io::Journal::kFileHeader + io::Journal::kRecordHeader + 20);
    f.put('\x55');
  }
  Health h;
  IngestCore c(Options(path), h);
  EXPECT_EQ(c.last_seq(), 3u);
  c.OnBackfillRequest(Request(1, {{1, 3}}));
  const auto got = Answer(c);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].seq(), 2u);
  EXPECT_EQ(got[2].seq(), 1u);
  EXPECT_EQ(got[2].flags(), kFlagLost);
  EXPECT_EQ(h.Value("backfill_lost"), 1u);
  EXPECT_EQ(h.Value("backfill_expired"), 0u);
}

// A power cut keeps only what was fdatasync'ed: the journal is cut to its synced bytes before the
// restart. With the service default (sync before publish) every published seq survives and the
// restarted ingest continues after them; with a background sync it would not.
uint64_t PublishThenCut(double sync_interval_s, std::set<uint64_t>* published, uint64_t* next_seq) {
  const std::string path = TempJournal();
  IngestOptions o = Options(path);
  o.journal.sync_interval_s = sync_interval_s;
  uint64_t synced = 0;
  {
    Health h;
    IngestCore c(o, h);
    c.OnVehicleState(Vs(kT0, 0));
    std::vector<msg::RssiMeasurement> out;
    for (int i = 0; i < 40; ++i) {
      Feed(c, "17,143\n17,140\n", kT0 + i * kS / 100, &out);
      for (const auto& m : out) published->insert(m.sample().seq());
    }
    synced = c.journal().synced_bytes();  // the power goes here
  }
  std::filesystem::resize_file(path, synced);
  Health h;
  IngestCore c(o, h);
  uint64_t kept = 0;
  for (uint64_t seq : *published) {
    msg::RssiSample s;
    if (c.ReadSample(seq, &s)) ++kept;
  }
  std::vector<msg::RssiMeasurement> out;
  Feed(c, "17,139\n", kT0 + kS, &out);
  *next_seq = out.empty() ? 0 : out[0].sample().seq();
  return kept;
}

TEST(IngestCore, APowerCutLosesNoPublishedMeasurementAndReusesNoPublishedSeq) {
  std::set<uint64_t> published;
  uint64_t next = 0;
  const uint64_t kept = PublishThenCut(0.0, &published, &next);
  ASSERT_EQ(published.size(), 80u);
  EXPECT_EQ(kept, 80u);
  EXPECT_EQ(next, 81u);
  // The old default, a background sync every 0.2 s, fails the same cut: published samples are
  // gone from the journal and the restarted ingest hands their seqs to new measurements.
  std::set<uint64_t> published_bg;
  const uint64_t kept_bg = PublishThenCut(60.0, &published_bg, &next);
  EXPECT_LT(kept_bg, 80u);
  EXPECT_TRUE(published_bg.count(next)) << "a reused seq";
}

}  // namespace
}  // namespace meshsense::ingest
