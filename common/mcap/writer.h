#pragma once
/// An MCAP writer: chunked (zstd or none), indexed (a Message Index per channel after each chunk,
/// a Chunk Index per chunk in the summary), with CRC-32s of every chunk, of the data section and
/// of the summary, Statistics, and Summary Offset records, so indexed readers (Foxglove, the mcap
/// CLI, @mcap/core's McapIndexedReader) seek and streaming readers read it top to bottom.
/// Schema and Channel records go into the chunk that holds the channel's first message, and again
/// into the summary.

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "common/mcap/mcap.h"

namespace meshsense::mcap {

struct WriterOptions {
  /// "zstd" or "" (no compression). A chunk that zstd does not shrink is stored uncompressed.
  std::string compression = "zstd";
  /// zstd's level (1 = fastest; 3 = zstd's default).
  int zstd_level = 3;
  /// A chunk is closed when its uncompressed records reach this many bytes.
  uint64_t chunk_size = 1 << 20;
  std::string profile;  ///< the Header's profile ("" = none; not a ROS profile)
  std::string library = "meshsense-mcap";
};

class Writer {
 public:
  /// Writes the magic and the Header to `out`, which must outlive the writer.
  explicit Writer(std::ostream& out, WriterOptions options = {});
  /// Closes the file if Close() was not called (errors are swallowed there: call Close()).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Returns the new schema's id (1, 2, ...).
  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  /// Returns the new channel's id (0, 1, ...). schema_id must come from AddSchema (or be 0).
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic,
                      const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata = {});
  /// Appends one message (times in ns since the epoch; sequence counts per channel from 1).
  /// Throws std::invalid_argument for an unknown channel or after Close().
  void Write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const void* data,
             size_t size);
  /// Writes out the open chunk, if any (Close() does too).
  void FlushChunk();
  /// Writes the open chunk, Data End, the summary, Summary Offsets, the Footer and the magic.
  void Close();

  const Statistics& statistics() const { return stats_; }
  /// Bytes handed to the stream so far.
  uint64_t bytes_written() const { return offset_; }
  /// Uncompressed bytes of records waiting in the open chunk.
  uint64_t open_chunk_bytes() const { return chunk_.size(); }

 private:
  void Emit(const std::string& bytes, bool data_section = true);
  void EnsureChannelInChunk(uint16_t channel_id);

  std::ostream& out_;
  WriterOptions options_;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;
  bool closed_ = false;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<uint32_t> sequence_;     // per channel
  std::vector<bool> channel_written_;  // Channel record already in the data section
  std::vector<bool> schema_written_;   // per schema id - 1
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics stats_;
  // The open chunk.
  std::string chunk_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // (time, offset)
  std::string compressed_;
  void* zstd_ = nullptr;  // ZSTD_CCtx, kept across chunks
};

}  // namespace meshsense::mcap
