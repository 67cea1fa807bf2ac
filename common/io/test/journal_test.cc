#include "common/io/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/io/crc32c.h"
#include "common/io/sample_record.h"

namespace meshsense::io {
namespace {

std::string TempPath(const std::string& tag) {
  std::string dir = (std::filesystem::temp_directory_path() / ("meshsense-jt-XXXXXX")).string();
  if (!mkdtemp(dir.data())) throw std::runtime_error("mkdtemp");
  return dir + "/" + tag + ".journal";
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
  r.status = SampleStatus::kLate;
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
  EXPECT_EQ(d.status, SampleStatus::kLate);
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
