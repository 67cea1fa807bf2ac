#pragma once
/// MCAP (https://mcap.dev/spec, version 0): the records meshsense writes and reads. A file is
/// magic, Header, data section (Schema, Channel, Chunk of compressed records, Message Index per
/// channel after each chunk, Data End with the data section's CRC-32), summary section (every
/// Schema and Channel, Statistics, a Chunk Index per chunk), Summary Offset records pointing at
/// each group, Footer (with the summary's CRC-32), magic. Every integer is little-endian; strings
/// and byte arrays carry a uint32 length (a chunk's records a uint64 one); maps and arrays a
/// uint32 length in bytes. Pure code: no I/O beyond the std::ostream a Writer is given.

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace meshsense::mcap {

inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

struct Schema {
  uint16_t id = 0;  ///< 0 is reserved ("no schema")
  std::string name, encoding, data;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time = 0, message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

struct ChunkIndex {
  uint64_t message_start_time = 0, message_end_time = 0;
  uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record's opcode
  uint64_t chunk_length = 0;        ///< whole Chunk record, opcode and length included
  std::map<uint16_t, uint64_t> message_index_offsets;  ///< channel -> its Message Index record
  uint64_t message_index_length = 0;                   ///< every Message Index after the chunk
  std::string compression;
  uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct SummaryOffset {
  Opcode group_opcode{};
  uint64_t group_start = 0, group_length = 0;
};

/// A malformed or truncated file (what is wrong, and where).
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace meshsense::mcap
