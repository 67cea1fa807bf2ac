#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "common/io/crc32c.h"
#include "common/mcap/reader.h"
#include "common/mcap/writer.h"

namespace meshsense::mcap {
namespace {

struct Written {
  uint16_t channel;
  uint64_t log_time, publish_time;
  std::string data;
};

// A file of `n` messages over three channels (two schemas), random payloads from a fixed seed.
std::string MakeFile(int n, WriterOptions options, std::vector<Written>* written) {
  std::ostringstream out;
  Writer w(out, options);
  const uint16_t s1 = w.AddSchema("meshsense::msg::A", "omgidl", "struct A { long x; };");
  const uint16_t s2 = w.AddSchema("meshsense::msg::B", "omgidl", "struct B { double y; };");
  const uint16_t c[3] = {w.AddChannel(s1, "A", "cdr", {{"partition", "n1"}}),
                         w.AddChannel(s2, "B", "cdr"),
                         w.AddChannel(s1, "A", "cdr", {{"partition", "n2"}})};
  std::mt19937_64 rng(7);
  for (int i = 0; i < n; ++i) {
    Written m{c[rng() % 3], 1'000'000'000ull + 1000ull * i, 999'000'000ull + 1000ull * i, {}};
    m.data.resize(4 + rng() % 200);
    for (auto& b : m.data) b = static_cast<char>(rng() % 7);  // compressible
    w.Write(m.channel, m.log_time, m.publish_time, m.data.data(), m.data.size());
    if (written) written->push_back(m);
  }
  w.Close();
  return out.str();
}

TEST(Crc32, KnownVector) {
  EXPECT_EQ(io::Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(io::Crc32("6789", 4, io::Crc32("12345", 5)), 0xCBF43926u);
}

void ExpectRoundTrip(const WriterOptions& options, const std::string& compression) {
  std::vector<Written> written;
  const std::string file = MakeFile(5000, options, &written);
  Reader r(file);
  EXPECT_EQ(r.library(), "meshsense-mcap");
  ASSERT_TRUE(r.has_summary());
  ASSERT_EQ(r.schemas().size(), 2u);
  ASSERT_EQ(r.channels().size(), 3u);
  EXPECT_EQ(r.schemas().at(1).name, "meshsense::msg::A");
  EXPECT_EQ(r.channels().at(2).metadata.at("partition"), "n2");
  ASSERT_TRUE(r.statistics());
  EXPECT_EQ(r.statistics()->message_count, 5000u);
  EXPECT_EQ(r.statistics()->channel_count, 3u);
  EXPECT_GT(r.statistics()->chunk_count, 5u);  // 64 KiB chunks of ~500 KB of records
  EXPECT_EQ(r.chunk_indexes().size(), r.statistics()->chunk_count);
  for (const auto& idx : r.chunk_indexes()) EXPECT_EQ(idx.compression, compression);
  EXPECT_EQ(r.summary_offsets().size(), 4u);  // schemas, channels, statistics, chunk indexes
  size_t i = 0;
  std::map<uint16_t, uint32_t> seq;
  const uint64_t n = r.ReadMessages([&](const MessageView& m) {
    ASSERT_LT(i, written.size());
    EXPECT_EQ(m.channel->id, written[i].channel);
    EXPECT_EQ(m.log_time, written[i].log_time);
    EXPECT_EQ(m.publish_time, written[i].publish_time);
    EXPECT_EQ(m.data, written[i].data);
    EXPECT_EQ(m.sequence, ++seq[m.channel->id]);
    ++i;
  });
  EXPECT_EQ(n, 5000u);
}

TEST(Mcap, RoundTripZstd) {
  WriterOptions o;
  o.chunk_size = 64 << 10;
  ExpectRoundTrip(o, "zstd");
}

TEST(Mcap, RoundTripUncompressed) {
  WriterOptions o;
  o.chunk_size = 64 << 10;
  o.compression = "";
  ExpectRoundTrip(o, "");
}

TEST(Mcap, EmptyFileIsValid) {
  const std::string file = MakeFile(0, {}, nullptr);
  Reader r(file);
  EXPECT_EQ(r.ReadMessages({}), 0u);
  EXPECT_EQ(r.statistics()->chunk_count, 0u);
  EXPECT_EQ(r.channels().size(), 3u);
}

TEST(Mcap, UnknownChannelAndLateWriteThrow) {
  std::ostringstream out;
  Writer w(out);
  EXPECT_THROW(w.Write(0, 1, 1, "x", 1), std::invalid_argument);
  EXPECT_THROW(w.AddChannel(5, "t", "cdr"), std::invalid_argument);
  const uint16_t c = w.AddChannel(0, "t", "cdr");
  w.Close();
  EXPECT_THROW(w.Write(c, 1, 1, "x", 1), std::invalid_argument);
}

// Every corrupted byte is caught by a CRC, a length, or a structural check; never a crash.
TEST(Mcap, CorruptionIsAFormatError) {
  WriterOptions o;
  o.chunk_size = 4 << 10;
  const std::string good = MakeFile(300, o, nullptr);
  std::mt19937 rng(3);
  int detected = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    std::string bad = good;
    bad[rng() % bad.size()] ^= static_cast<char>(1 + rng() % 255);
    try {
      Reader r(bad);
      r.ReadMessages([](const MessageView&) {});
    } catch (const FormatError&) {
      ++detected;
    }
  }
  // Every byte of the file is under a CRC (data section, chunks, summary) except the Data End
  // record itself and the footer's CRC field: nearly every flip must be caught.
  EXPECT_GE(detected, trials * 95 / 100);
  for (size_t cut : {good.size() - 1, good.size() / 2, size_t{20}, size_t{0}})
    EXPECT_THROW(
        {
          Reader r(std::string_view(good).substr(0, cut));
          r.ReadMessages({});
        },
        FormatError);
}

TEST(Mcap, HostileChunkSizeIsRejected) {
  WriterOptions o;
  o.compression = "";
  const std::string good = MakeFile(10, o, nullptr);
  ReaderLimits limits;
  limits.max_chunk_bytes = 100;  // the one chunk is larger
  Reader r(good, limits);
  EXPECT_THROW(r.ReadMessages({}), FormatError);
}

}  // namespace
}  // namespace meshsense::mcap
