#pragma once
/// An MCAP reader over a file held in memory: checks the magic at both ends, the Footer, the
/// summary's CRC-32 and records, then reads the data section top to bottom, checking every
/// record's length, every chunk's size and CRC-32 (zstd or uncompressed chunks), the data
/// section's CRC-32, the Chunk Indexes against the chunks found and the Statistics against the
/// messages found. Anything malformed throws FormatError (saying what and where); nothing is
/// trusted, so the fuzzer (tests/fuzz) feeds it arbitrary bytes.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/mcap/mcap.h"

namespace meshsense::mcap {

struct MessageView {
  const Channel* channel = nullptr;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::string_view data;  ///< valid during the callback only
};

struct ReaderLimits {
  /// A chunk claiming more uncompressed bytes than this is rejected (a hostile size field must
  /// not allocate gigabytes).
  uint64_t max_chunk_bytes = 256ull << 20;
};

class Reader {
 public:
  /// Parses the header, footer and summary of `file` (which must outlive the reader).
  explicit Reader(std::string_view file, ReaderLimits limits = {});

  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  /// Schemas and channels of the summary, completed by those met in the data section.
  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  const std::optional<Statistics>& statistics() const { return statistics_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const std::vector<SummaryOffset>& summary_offsets() const { return summary_offsets_; }
  bool has_summary() const { return summary_start_ != 0; }

  /// Reads every message in file order, calling `on_message` for each (may be empty); returns the
  /// number of messages. Throws FormatError on the first inconsistency.
  uint64_t ReadMessages(const std::function<void(const MessageView&)>& on_message);

 private:
  void ReadSummary();
  void OnRecord(uint8_t op, std::string_view content, uint64_t offset, bool in_chunk);
  void ReadChunk(std::string_view content, uint64_t offset);

  std::string_view file_;
  ReaderLimits limits_;
  std::string profile_, library_;
  uint64_t summary_start_ = 0, summary_offset_start_ = 0, data_end_ = 0;
  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<SummaryOffset> summary_offsets_;
  // While reading messages.
  const std::function<void(const MessageView&)>* on_message_ = nullptr;
  uint64_t messages_ = 0;
  std::vector<uint64_t> chunks_seen_;
  std::string chunk_buffer_;
};

}  // namespace meshsense::mcap
