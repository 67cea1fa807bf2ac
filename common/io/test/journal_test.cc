#include "common/io/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/io/crc32c.h"
#include "common/io/sample_record.h"
#include "tests/support/temp_dir.h"

namespace meshsense::io {
namespace {

std::string TempPath(const std::string& tag) {
  return testing::MakeTempDir("jt") + "/" + tag + ".journal";
}

JournalOptions Opts(const std::string& path) {
  JournalOptions o;
  o.path = path;
  o.kind = kIngestJournal;
  o.sync_interval_s = 0.05;
  return o;
}

std::vector<SampleRecord> ReadAll(const std::string& path, JournalRecovery* rec = nullptr) {
  std::vector<SampleRecord> out;
  Journal j(Opts(path), [&](uint64_t, const char* p, size_t n) {
    SampleRecord r;
    if (DecodeSample(p, n, &r)) out.push_back(r);
  });
  if (rec) *rec = j.recovery();
  return out;
}

void WriteN(const std::string& path, uint64_t first, uint64_t n) {
  Journal j(Opts(path), nullptr);
  for (uint64_t s = first; s < first + n; ++s) {
    SampleRecord r;
    r.seq = s;
    r.emitter_id = static_cast<uint32_t>(s % 7);
    r.x_m = static_cast<double>(s);
    char buf[kSampleRecordBytes];
    EncodeSample(r, buf);
    j.Append(buf, sizeof(buf));
    if (s % 10 == 0) {
      ASSERT_TRUE(j.Flush());
    }
  }
}

TEST(Crc32c, KnownVector) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xE3069283u);
  // Incremental equals one shot.
  EXPECT_EQ(Crc32c("6789", 4, Crc32c("12345", 5)), 0xE3069283u);
}

TEST(SampleRecord, RoundTrip) {
  SampleRecord r;
  r.seq = 123456789012ull;
  r.stamp_ns = -5;
  r.vehicle_id = 3;
  r.emitter_id = 77;
  r.rssi_dbm = -71.5f;
  r.psi_rad = 1.25f;
  r.x_m = 1.5;
  r.y_m = -2.5;
  r.z_m = 100;
  r.flags = 5;
  r.status = SampleStatus::kFusedLate;
  char buf[kSampleRecordBytes];
  EncodeSample(r, buf);
  SampleRecord d;
  ASSERT_TRUE(DecodeSample(buf, sizeof(buf), &d));
  EXPECT_EQ(d.seq, r.seq);
  EXPECT_EQ(d.stamp_ns, r.stamp_ns);
  EXPECT_EQ(d.vehicle_id, 3u);
  EXPECT_EQ(d.emitter_id, 77u);
  EXPECT_EQ(d.rssi_dbm, r.rssi_dbm);
  EXPECT_EQ(d.psi_rad, r.psi_rad);
  EXPECT_EQ(d.z_m, 100);
  EXPECT_EQ(d.flags, 5);
  EXPECT_EQ(d.status, SampleStatus::kFusedLate);
  EXPECT_FALSE(DecodeSample(buf, 63, &d));
}

TEST(Journal, AppendFlushReopenReadsEverythingInOrder) {
  const std::string path = TempPath("a");
  WriteN(path, 1, 1000);
  JournalRecovery rec;
  auto all = ReadAll(path, &rec);
  ASSERT_EQ(all.size(), 1000u);
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].seq, i + 1);
  EXPECT_EQ(rec.records, 1000u);
  EXPECT_EQ(rec.torn_bytes, 0u);
  EXPECT_EQ(rec.corrupt_bytes, 0u);
  // Appending after a reopen continues the same file.
  WriteN(path, 1001, 5);
  EXPECT_EQ(ReadAll(path).size(), 1005u);
}

TEST(Journal, TornTailIsCutAndAppendsContinueCleanly) {
  const std::string path = TempPath("torn");
  WriteN(path, 1, 50);
  const auto size = std::filesystem::file_size(path);
  // A crash in the middle of the last record: keep half of it.
  std::filesystem::resize_file(path, size - Journal::RecordBytes(kSampleRecordBytes) / 2);
  JournalRecovery rec;
  auto all = ReadAll(path, &rec);
  EXPECT_EQ(all.size(), 49u);
  EXPECT_EQ(rec.torn_bytes, Journal::RecordBytes(kSampleRecordBytes) / 2);
  EXPECT_EQ(std::filesystem::file_size(path), size - Journal::RecordBytes(kSampleRecordBytes));
  WriteN(path, 50, 3);
  all = ReadAll(path, &rec);
  ASSERT_EQ(all.size(), 52u);
  EXPECT_EQ(all.back().seq, 52u);
  EXPECT_EQ(rec.torn_bytes, 0u);
}

TEST(Journal, GarbageTailIsCut) {
  const std::string path = TempPath("garbage");
  WriteN(path, 1, 10);
  {
    std::ofstream f(path, std::ios::app | std::ios::binary);
    f << std::string(37, '\0') << "\xA5\x5A\x40" << std::string(20, 'x');
  }
  JournalRecovery rec;
  EXPECT_EQ(ReadAll(path, &rec).size(), 10u);
  EXPECT_EQ(rec.torn_bytes, 60u);
}

TEST(Journal, CorruptRecordInTheMiddleIsSkippedNotTheRest) {
  const std::string path = TempPath("corrupt");
  WriteN(path, 1, 20);
  {
    // Flip one payload byte of record 5.
    const int fd = ::open(path.c_str(), O_RDWR);
    const off_t at = static_cast<off_t>(Journal::kFileHeader +
                                        4 * Journal::RecordBytes(kSampleRecordBytes) + 20);
    char c;
    ASSERT_EQ(pread(fd, &c, 1, at), 1);
    c ^= 0x40;
    ASSERT_EQ(pwrite(fd, &c, 1, at), 1);
    ::close(fd);
  }
  JournalRecovery rec;
  auto all = ReadAll(path, &rec);
  ASSERT_EQ(all.size(), 19u);
  EXPECT_EQ(all[3].seq, 4u);
  EXPECT_EQ(all[4].seq, 6u);
  EXPECT_EQ(rec.corrupt_regions, 1u);
  EXPECT_EQ(rec.corrupt_bytes, Journal::RecordBytes(kSampleRecordBytes));
  EXPECT_EQ(rec.torn_bytes, 0u);
}

TEST(Journal, TornHeaderStartsAfresh) {
  const std::string path = TempPath("hdr");
  { std::ofstream(path, std::ios::binary) << "MSJO"; }
  JournalRecovery rec;
  EXPECT_EQ(ReadAll(path, &rec).size(), 0u);
  EXPECT_TRUE(rec.created);
  WriteN(path, 1, 2);
  EXPECT_EQ(ReadAll(path).size(), 2u);
}

TEST(Journal, RefusesAForeignFileAndAnotherKind) {
  const std::string path = TempPath("foreign");
  { std::ofstream(path) << "this is somebody's precious text file\n"; }
  EXPECT_THROW(ReadAll(path), std::runtime_error);
  const std::string path2 = TempPath("kind");
  WriteN(path2, 1, 1);
  JournalOptions o = Opts(path2);
  o.kind = kFusionJournal;
  EXPECT_THROW(Journal(o, nullptr), std::runtime_error);
}

TEST(Journal, OneWriterPerFile) {
  const std::string path = TempPath("lock");
  Journal a(Opts(path), nullptr);
  try {
    Journal b(Opts(path), nullptr);
    FAIL() << "a second writer opened the same journal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
}

TEST(Journal, ReadAtQueuedAndWrittenRecords) {
  const std::string path = TempPath("readat");
  Journal j(Opts(path), nullptr);
  std::vector<uint64_t> offsets;
  for (uint64_t s = 1; s <= 30; ++s) {
    SampleRecord r;
    r.seq = s;
    char buf[kSampleRecordBytes];
    EncodeSample(r, buf);
    offsets.push_back(j.Append(buf, sizeof(buf)));
    if (s == 20) {
      ASSERT_TRUE(j.Flush());
    }
  }
  for (uint64_t s = 1; s <= 30; ++s) {
    char buf[kSampleRecordBytes];
    ASSERT_EQ(j.ReadAt(offsets[s - 1], buf, sizeof(buf)), kSampleRecordBytes) << s;
    SampleRecord r;
    ASSERT_TRUE(DecodeSample(buf, sizeof(buf), &r));
    EXPECT_EQ(r.seq, s);
  }
  char buf[kSampleRecordBytes];
  EXPECT_EQ(j.ReadAt(offsets[3] + 1, buf, sizeof(buf)), 0u);
}

// Segments and retention (docs/datapath.md, "Journal format").

constexpr uint64_t kRec = Journal::RecordBytes(kSampleRecordBytes);
// Room for exactly ten sample records per segment.
constexpr uint64_t kTenPerSegment = Journal::kFileHeader + 10 * kRec;

JournalOptions SegOpts(const std::string& path, int retain = 0) {
  JournalOptions o = Opts(path);
  o.max_record_bytes = kSampleRecordBytes;
  o.segment_bytes = kTenPerSegment;
  o.retain_segments = retain;
  o.sync_interval_s = 3600;  // only the syncs that Flush, rotation and close do
  return o;
}

uint64_t AppendSeq(Journal& j, uint64_t seq) {
  SampleRecord r;
  r.seq = seq;
  r.x_m = static_cast<double>(seq);
  char buf[kSampleRecordBytes];
  EncodeSample(r, buf);
  return j.Append(buf, sizeof(buf));
}

// Seq of the record at `offset`, 0 when it cannot be read.
uint64_t SeqAt(const Journal& j, uint64_t offset) {
  char buf[kSampleRecordBytes];
  if (j.ReadAt(offset, buf, sizeof(buf)) != kSampleRecordBytes) return 0;
  SampleRecord r;
  return DecodeSample(buf, sizeof(buf), &r) ? r.seq : 0;
}

struct Replay {
  std::vector<uint64_t> seqs, offsets;
  JournalRecovery rec;
};

Replay ReplayWith(const JournalOptions& o) {
  Replay out;
  Journal j(o, [&](uint64_t offset, const char* p, size_t n) {
    SampleRecord r;
    ASSERT_TRUE(DecodeSample(p, n, &r));
    out.seqs.push_back(r.seq);
    out.offsets.push_back(offset);
  });
  out.rec = j.recovery();
  return out;
}

std::vector<uint64_t> Range(uint64_t first, uint64_t last) {
  std::vector<uint64_t> v;
  for (uint64_t s = first; s <= last; ++s) v.push_back(s);
  return v;
}

TEST(JournalSegments, RotatesAtTheSegmentSizeAndReadsAcrossTheSplitBeforeAndAfterFlush) {
  const std::string path = TempPath("rot");
  Journal j(SegOpts(path), nullptr);
  EXPECT_EQ(j.segments(), 1u);
  std::vector<uint64_t> offsets;
  // 25 records in one batch: two rotations decided while everything is still queued.
  for (uint64_t s = 1; s <= 25; ++s) offsets.push_back(AppendSeq(j, s));
  for (uint64_t s = 1; s <= 25; ++s) EXPECT_EQ(SeqAt(j, offsets[s - 1]), s) << "queued " << s;
  EXPECT_EQ(j.rotations(), 0u);  // Append does no I/O
  ASSERT_TRUE(j.Flush());
  EXPECT_EQ(j.rotations(), 2u);
  EXPECT_EQ(j.segments(), 3u);
  EXPECT_EQ(j.current_segment(), 2u);
  for (uint64_t s = 1; s <= 25; ++s) EXPECT_EQ(SeqAt(j, offsets[s - 1]), s) << "written " << s;
  // Ten records per segment; each new segment starts right after its header.
  EXPECT_EQ(offsets[9], Journal::Logical(0, Journal::kFileHeader + 9 * kRec));
  EXPECT_EQ(offsets[10], Journal::Logical(1, Journal::kFileHeader));
  EXPECT_EQ(offsets[20], Journal::Logical(2, Journal::kFileHeader));
  EXPECT_EQ(std::filesystem::file_size(path), kTenPerSegment);
  EXPECT_EQ(Journal::SegmentPath(path, 1), path + ".000001");
  EXPECT_EQ(std::filesystem::file_size(path + ".000001"), kTenPerSegment);
  EXPECT_EQ(std::filesystem::file_size(path + ".000002"), Journal::kFileHeader + 5 * kRec);
  // The old segments were synced whole at the rotations; the new one up to its header at least.
  EXPECT_GE(j.synced_bytes(), Journal::Logical(2, Journal::kFileHeader));
  // One record at a time with a flush each: rotation at the same boundary.
  for (uint64_t s = 26; s <= 31; ++s) {
    offsets.push_back(AppendSeq(j, s));
    ASSERT_TRUE(j.Flush());
  }
  EXPECT_EQ(offsets[30], Journal::Logical(3, Journal::kFileHeader));
  EXPECT_EQ(j.rotations(), 3u);
  EXPECT_EQ(SeqAt(j, offsets[30]), 31u);
  EXPECT_EQ(SeqAt(j, offsets[3]), 4u);
  EXPECT_EQ(SeqAt(j, offsets[3] + 1), 0u);
  EXPECT_EQ(SeqAt(j, Journal::Logical(7, Journal::kFileHeader)), 0u);  // no such segment
}

TEST(JournalSegments, OffsetsStayValidAcrossReopen) {
  const std::string path = TempPath("reopen");
  std::vector<uint64_t> offsets;
  {
    Journal j(SegOpts(path), nullptr);
    for (uint64_t s = 1; s <= 25; ++s) {
      offsets.push_back(AppendSeq(j, s));
      if (s % 4 == 0) {
        ASSERT_TRUE(j.Flush());
      }
    }
  }
  const Replay r = ReplayWith(SegOpts(path));
  EXPECT_EQ(r.seqs, Range(1, 25));
  EXPECT_EQ(r.offsets, offsets);  // the recovery callback hands out the same logical offsets
  EXPECT_EQ(r.rec.segments, 3u);
  EXPECT_EQ(r.rec.records, 25u);
  EXPECT_FALSE(r.rec.created);
  Journal j(SegOpts(path), nullptr);
  for (uint64_t s = 1; s <= 25; ++s) EXPECT_EQ(SeqAt(j, offsets[s - 1]), s);
  // Appends continue in the newest segment.
  EXPECT_EQ(AppendSeq(j, 26), Journal::Logical(2, Journal::kFileHeader + 5 * kRec));
}

TEST(JournalSegments, RetentionDeletesTheOldestAndTheirOffsetsReadAsNothing) {
  const std::string path = TempPath("retain");
  std::vector<uint64_t> offsets;
  {
    Journal j(SegOpts(path, 3), nullptr);
    for (uint64_t s = 1; s <= 55; ++s) {
      offsets.push_back(AppendSeq(j, s));
      if (s % 3 == 0) {
        ASSERT_TRUE(j.Flush());
      }
    }
    ASSERT_TRUE(j.Flush());
    EXPECT_EQ(j.rotations(), 5u);
    EXPECT_EQ(j.segments(), 3u);  // 3, 4, 5
    EXPECT_EQ(j.deleted_segments(), 3u);
    EXPECT_EQ(j.first_retained_offset(), Journal::Logical(3, Journal::kFileHeader));
    for (uint64_t s = 1; s <= 30; ++s) EXPECT_EQ(SeqAt(j, offsets[s - 1]), 0u) << s;
    for (uint64_t s = 31; s <= 55; ++s) EXPECT_EQ(SeqAt(j, offsets[s - 1]), s) << s;
    // Segment 0 stays as the lock, cut to its header; the others are gone.
    EXPECT_EQ(std::filesystem::file_size(path), Journal::kFileHeader);
    EXPECT_FALSE(std::filesystem::exists(path + ".000001"));
    EXPECT_FALSE(std::filesystem::exists(path + ".000002"));
    EXPECT_TRUE(std::filesystem::exists(path + ".000003"));
    // Still one writer per journal.
    EXPECT_THROW(Journal(SegOpts(path, 3), nullptr), std::runtime_error);
  }
  // A restart replays only what is retained.
  Replay r = ReplayWith(SegOpts(path, 3));
  EXPECT_EQ(r.seqs, Range(31, 55));
  EXPECT_EQ(r.rec.segments, 3u);
  EXPECT_EQ(r.rec.torn_bytes, 0u);
  EXPECT_EQ(r.rec.corrupt_bytes, 0u);
  {
    Journal j(SegOpts(path, 3), nullptr);
    EXPECT_EQ(SeqAt(j, offsets[0]), 0u);
    EXPECT_EQ(SeqAt(j, offsets[30]), 31u);
    EXPECT_EQ(j.deleted_segments(), 0u);
  }
  // Fewer segments configured than there are: the oldest go at open.
  {
    Journal j(SegOpts(path, 2), nullptr);
    EXPECT_EQ(j.deleted_segments(), 1u);
    EXPECT_EQ(j.segments(), 2u);
  }
  r = ReplayWith(SegOpts(path, 2));
  EXPECT_EQ(r.seqs, Range(41, 55));
  // Keep-all (0) never deletes.
  const std::string all = TempPath("keepall");
  {
    Journal j(SegOpts(all, 0), nullptr);
    for (uint64_t s = 1; s <= 55; ++s) AppendSeq(j, s);
    ASSERT_TRUE(j.Flush());
    EXPECT_EQ(j.segments(), 6u);
    EXPECT_EQ(j.deleted_segments(), 0u);
  }
  EXPECT_EQ(ReplayWith(SegOpts(all, 0)).seqs, Range(1, 55));
  // Remove() leaves nothing of either.
  Journal::Remove(path);
  Journal::Remove(all);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".000005"));
  EXPECT_FALSE(std::filesystem::exists(all + ".000003"));
  EXPECT_TRUE(ReplayWith(SegOpts(path, 3)).rec.created);
}

TEST(JournalSegments, TornTailInTheNewestSegmentIsCutOnlyThere) {
  const std::string path = TempPath("segtorn");
  {
    Journal j(SegOpts(path, 3), nullptr);
    for (uint64_t s = 1; s <= 35; ++s) AppendSeq(j, s);
    ASSERT_TRUE(j.Flush());
  }
  const std::string newest = path + ".000003";
  const auto size = std::filesystem::file_size(newest);
  std::filesystem::resize_file(newest, size - kRec / 2);
  Replay r = ReplayWith(SegOpts(path, 3));
  EXPECT_EQ(r.seqs, Range(11, 34));
  EXPECT_EQ(r.rec.torn_bytes, kRec / 2);
  EXPECT_EQ(r.rec.corrupt_bytes, 0u);
  EXPECT_EQ(std::filesystem::file_size(newest), size - kRec);
  {
    Journal j(SegOpts(path, 3), nullptr);
    EXPECT_EQ(AppendSeq(j, 35), Journal::Logical(3, Journal::kFileHeader + 4 * kRec));
  }
  EXPECT_EQ(ReplayWith(SegOpts(path, 3)).seqs, Range(11, 35));

  // Garbage after the last record of an older segment is a corrupt region there, not a torn
  // tail: counted, left in place, and the newer segments still replay.
  const std::string older = path + ".000002";
  const auto older_size = std::filesystem::file_size(older);
  {
    std::ofstream f(older, std::ios::app | std::ios::binary);
    f << std::string(20, 'x');
  }
  r = ReplayWith(SegOpts(path, 3));
  EXPECT_EQ(r.seqs, Range(11, 35));
  EXPECT_EQ(r.rec.torn_bytes, 0u);
  EXPECT_EQ(r.rec.corrupt_bytes, 20u);
  EXPECT_EQ(r.rec.corrupt_regions, 1u);
  EXPECT_EQ(std::filesystem::file_size(older), older_size + 20);

  // A crash right after a rotation created the newest segment, before its header was written.
  { std::ofstream(path + ".000004", std::ios::binary) << "MSJ"; }
  r = ReplayWith(SegOpts(path, 0));
  EXPECT_EQ(r.seqs, Range(11, 35));
  EXPECT_EQ(r.rec.torn_bytes, 3u);
  EXPECT_EQ(std::filesystem::file_size(path + ".000004"), Journal::kFileHeader);
}

TEST(JournalSegments, ALegacySingleFileJournalReplaysAsSegmentZeroAndRotatesOnward) {
  // Written byte by byte in the one-file format the journal had before segments.
  const std::string path = TempPath("legacy");
  std::string file(8, '\0');
  std::memcpy(file.data(), "MSJOURN1", 8);
  const uint32_t kind = kIngestJournal;
  file.append(reinterpret_cast<const char*>(&kind), 4);
  const uint32_t hcrc = Crc32c(file.data(), 12);
  file.append(reinterpret_cast<const char*>(&hcrc), 4);
  std::vector<uint64_t> file_offsets;
  for (uint64_t s = 1; s <= 30; ++s) {
    SampleRecord r;
    r.seq = s;
    char payload[kSampleRecordBytes];
    EncodeSample(r, payload);
    char head[8];
    const uint16_t magic = 0x5AA5, len = kSampleRecordBytes;
    std::memcpy(head, &magic, 2);
    std::memcpy(head + 2, &len, 2);
    const uint32_t crc = Crc32c(payload, len, Crc32c(head, 4));
    std::memcpy(head + 4, &crc, 4);
    file_offsets.push_back(file.size());
    file.append(head, 8);
    file.append(payload, len);
  }
  { std::ofstream(path, std::ios::binary) << file; }
  // Its file offsets are its logical offsets (segment 0). It is bigger than a segment now: the
  // first append rotates.
  const Replay r = ReplayWith(SegOpts(path, 3));
  EXPECT_EQ(r.seqs, Range(1, 30));
  EXPECT_EQ(r.offsets, file_offsets);
  EXPECT_EQ(r.rec.segments, 1u);
  {
    Journal j(SegOpts(path, 3), nullptr);
    EXPECT_EQ(SeqAt(j, file_offsets[29]), 30u);
    EXPECT_EQ(AppendSeq(j, 31), Journal::Logical(1, Journal::kFileHeader));
    ASSERT_TRUE(j.Flush());
    EXPECT_EQ(j.segments(), 2u);
    EXPECT_EQ(SeqAt(j, file_offsets[0]), 1u);
  }
  EXPECT_EQ(ReplayWith(SegOpts(path, 3)).seqs, Range(1, 31));
}

TEST(JournalSegments, APowerCutAfterARotationLeavesEverySyncedRecord) {
  // A background sync that never comes: only rotations (and Flush with a 0 interval) sync.
  const std::string path = TempPath("segpower");
  uint64_t synced = 0;
  {
    Journal j(SegOpts(path, 3), nullptr);
    for (uint64_t s = 1; s <= 23; ++s) AppendSeq(j, s);
    ASSERT_TRUE(j.Flush());
    synced = j.synced_bytes();
    // The two rotations synced segments 0 and 1 whole, and segment 2's header.
    EXPECT_EQ(synced, Journal::Logical(2, Journal::kFileHeader));
    EXPECT_EQ(j.syncs(), 2u);
  }
  // The power goes: the newest segment keeps only its synced bytes.
  std::filesystem::resize_file(path + ".000002", Journal::InSegment(synced));
  EXPECT_EQ(ReplayWith(SegOpts(path, 3)).seqs, Range(1, 20));

  // With a sync in every Flush the cut loses nothing that Flush returned.
  const std::string path0 = TempPath("segpower0");
  {
    JournalOptions o = SegOpts(path0, 3);
    o.sync_interval_s = 0;
    Journal j(o, nullptr);
    for (uint64_t s = 1; s <= 23; ++s) AppendSeq(j, s);
    ASSERT_TRUE(j.Flush());
    synced = j.synced_bytes();
    EXPECT_EQ(synced, j.end());
  }
  std::filesystem::resize_file(path0 + ".000002", Journal::InSegment(synced));
  EXPECT_EQ(ReplayWith(SegOpts(path0, 3)).seqs, Range(1, 23));
}

TEST(JournalSegments, AJournalOfAnotherKindIsRefusedBeforeRetentionDeletesAnything) {
  const std::string path = TempPath("segkind");
  {
    JournalOptions o = SegOpts(path, 0);
    o.kind = kFusionJournal;
    Journal j(o, nullptr);
    for (uint64_t s = 1; s <= 35; ++s) AppendSeq(j, s);
  }
  const auto size0 = std::filesystem::file_size(path);
  EXPECT_THROW(Journal(SegOpts(path, 2), nullptr), std::runtime_error);
  EXPECT_EQ(std::filesystem::file_size(path), size0);
  for (uint32_t i = 1; i <= 3; ++i)
    EXPECT_TRUE(std::filesystem::exists(Journal::SegmentPath(path, i)));
  // Names that only look like segments are not read.
  { std::ofstream(path + ".0000001") << "not a segment"; }
  { std::ofstream(path + ".000002.bak") << "not a segment"; }
  JournalOptions o = SegOpts(path, 0);
  o.kind = kFusionJournal;
  EXPECT_EQ(ReplayWith(o).seqs, Range(1, 35));
}

TEST(JournalSegments, DeletingTheFileAtThePathDeletesTheJournalAndOrphansItsSegments) {
  // What "delete the journal for a fresh start" did before segments (docs/operations.md).
  const std::string path = TempPath("orphan");
  {
    Journal j(SegOpts(path, 0), nullptr);
    for (uint64_t s = 1; s <= 25; ++s) AppendSeq(j, s);
  }
  std::filesystem::remove(path);
  Replay r = ReplayWith(SegOpts(path, 0));
  EXPECT_TRUE(r.seqs.empty());
  EXPECT_TRUE(r.rec.created);
  EXPECT_EQ(r.rec.orphaned_segments, 2u);
  EXPECT_TRUE(std::filesystem::exists(path + ".000001.orphaned"));
  EXPECT_TRUE(std::filesystem::exists(path + ".000002.orphaned"));
  {
    Journal j(SegOpts(path, 0), nullptr);
    for (uint64_t s = 101; s <= 115; ++s) AppendSeq(j, s);
  }
  r = ReplayWith(SegOpts(path, 0));
  EXPECT_EQ(r.seqs, Range(101, 115));
  EXPECT_EQ(r.rec.orphaned_segments, 0u);
}

TEST(JournalSegments, RefusesBadSegmentOptions) {
  JournalOptions o = SegOpts(TempPath("opts"), 1);
  EXPECT_THROW(Journal(o, nullptr), std::runtime_error);  // retain 1: nothing complete kept
  o.retain_segments = 2;
  o.segment_bytes = Journal::kFileHeader + kRec - 1;  // not even one record
  EXPECT_THROW(Journal(o, nullptr), std::runtime_error);
  o.segment_bytes = Journal::kFileHeader + kRec;
  Journal j(o, nullptr);
  // One record per segment.
  AppendSeq(j, 1);
  EXPECT_EQ(AppendSeq(j, 2), Journal::Logical(1, Journal::kFileHeader));
}

TEST(Journal, BackgroundSyncHappens) {
  const std::string path = TempPath("sync");
  Journal j(Opts(path), nullptr);
  char buf[kSampleRecordBytes] = {};
  j.Append(buf, sizeof(buf));
  ASSERT_TRUE(j.Flush());
  for (int i = 0; i < 200 && j.syncs() == 0; ++i) usleep(10'000);
  EXPECT_GE(j.syncs(), 1u);
}

}  // namespace
}  // namespace meshsense::io
