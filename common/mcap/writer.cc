#include "common/mcap/writer.h"

#include <zstd.h>

#include <algorithm>
#include <stdexcept>

#include "common/io/crc32c.h"

namespace meshsense::mcap {

namespace {

// Little-endian appenders over a byte string.
void U8(std::string& b, uint8_t v) { b.push_back(static_cast<char>(v)); }
template <class T>
void Le(std::string& b, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void Str(std::string& b, const std::string& s) {
  Le<uint32_t>(b, static_cast<uint32_t>(s.size()));
  b += s;
}
// A uint32 byte-length prefix, patched once the content is appended.
size_t BeginLength32(std::string& b) {
  Le<uint32_t>(b, 0);
  return b.size();
}
void EndLength32(std::string& b, size_t start) {
  const auto n = static_cast<uint32_t>(b.size() - start);
  for (int i = 0; i < 4; ++i) b[start - 4 + i] = static_cast<char>((n >> (8 * i)) & 0xff);
}
// Opcode, uint64 content length, content.
void Record(std::string& out, Opcode op, const std::string& content) {
  U8(out, static_cast<uint8_t>(op));
  Le<uint64_t>(out, content.size());
  out += content;
}

std::string SchemaRecord(const Schema& s) {
  std::string c;
  Le<uint16_t>(c, s.id);
  Str(c, s.name);
  Str(c, s.encoding);
  Str(c, s.data);
  std::string r;
  Record(r, Opcode::kSchema, c);
  return r;
}

std::string ChannelRecord(const Channel& ch) {
  std::string c;
  Le<uint16_t>(c, ch.id);
  Le<uint16_t>(c, ch.schema_id);
  Str(c, ch.topic);
  Str(c, ch.message_encoding);
  const size_t m = BeginLength32(c);
  for (const auto& [k, v] : ch.metadata) {
    Str(c, k);
    Str(c, v);
  }
  EndLength32(c, m);
  std::string r;
  Record(r, Opcode::kChannel, c);
  return r;
}

}  // namespace

Writer::Writer(std::ostream& out, WriterOptions options) : out_(out), options_(std::move(options)) {
  if (!options_.compression.empty() && options_.compression != "zstd")
    throw std::invalid_argument("mcap: unsupported compression '" + options_.compression + "'");
  std::string head(kMagic, sizeof(kMagic));
  std::string c;
  Str(c, options_.profile);
  Str(c, options_.library);
  Record(head, Opcode::kHeader, c);
  Emit(head);
}

Writer::~Writer() {
  if (zstd_) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
  if (closed_) return;
  try {
    Close();
  } catch (...) {
  }
}

void Writer::Emit(const std::string& bytes, bool data_section) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw std::runtime_error("mcap: write failed");
  if (data_section) data_crc_ = io::Crc32(bytes.data(), bytes.size(), data_crc_);
  offset_ += bytes.size();
}

uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding,
                           const std::string& data) {
  if (schemas_.size() >= 0xfffe) throw std::invalid_argument("mcap: too many schemas");
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  schemas_.push_back(s);
  schema_written_.push_back(false);
  return s.id;
}

uint16_t Writer::AddChannel(uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) throw std::invalid_argument("mcap: unknown schema id");
  if (channels_.size() >= 0xffff) throw std::invalid_argument("mcap: too many channels");
  Channel ch{static_cast<uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  channels_.push_back(ch);
  sequence_.push_back(0);
  channel_written_.push_back(false);
  return ch.id;
}

void Writer::EnsureChannelInChunk(uint16_t channel_id) {
  if (channel_written_[channel_id]) return;
  const Channel& ch = channels_[channel_id];
  if (ch.schema_id != 0 && !schema_written_[ch.schema_id - 1]) {
    chunk_ += SchemaRecord(schemas_[ch.schema_id - 1]);
    schema_written_[ch.schema_id - 1] = true;
  }
  chunk_ += ChannelRecord(ch);
  channel_written_[channel_id] = true;
}

void Writer::Write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const void* data,
                   size_t size) {
  if (closed_) throw std::invalid_argument("mcap: write after Close()");
  if (channel_id >= channels_.size()) throw std::invalid_argument("mcap: unknown channel id");
  EnsureChannelInChunk(channel_id);
  if (chunk_index_.empty()) chunk_start_ = chunk_end_ = log_time;
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());

  U8(chunk_, static_cast<uint8_t>(Opcode::kMessage));
  Le<uint64_t>(chunk_, 2 + 4 + 8 + 8 + size);
  Le<uint16_t>(chunk_, channel_id);
  Le<uint32_t>(chunk_, ++sequence_[channel_id]);
  Le<uint64_t>(chunk_, log_time);
  Le<uint64_t>(chunk_, publish_time);
  chunk_.append(static_cast<const char*>(data), size);

  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = log_time;
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) FlushChunk();
}

void Writer::FlushChunk() {
  if (chunk_.empty()) return;
  ChunkIndex idx;
  idx.message_start_time = chunk_index_.empty() ? 0 : chunk_start_;
  idx.message_end_time = chunk_index_.empty() ? 0 : chunk_end_;
  idx.uncompressed_size = chunk_.size();
  const uint32_t crc = io::Crc32(chunk_.data(), chunk_.size());

  const std::string* records = &chunk_;
  if (options_.compression == "zstd") {
    if (!zstd_) zstd_ = ZSTD_createCCtx();
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n =
        ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_), compressed_.data(), compressed_.size(),
                          chunk_.data(), chunk_.size(), options_.zstd_level);
    if (ZSTD_isError(n))
      throw std::runtime_error(std::string("mcap: zstd: ") + ZSTD_getErrorName(n));
    if (n < chunk_.size()) {
      compressed_.resize(n);
      records = &compressed_;
      idx.compression = "zstd";
    }
  }
  idx.compressed_size = records->size();

  std::string c;
  c.reserve(records->size() + 64);
  Le<uint64_t>(c, idx.message_start_time);
  Le<uint64_t>(c, idx.message_end_time);
  Le<uint64_t>(c, idx.uncompressed_size);
  Le<uint32_t>(c, crc);
  Str(c, idx.compression);
  Le<uint64_t>(c, records->size());
  c += *records;
  std::string rec;
  Record(rec, Opcode::kChunk, c);
  idx.chunk_start_offset = offset_;
  idx.chunk_length = rec.size();
  Emit(rec);

  // One Message Index per channel, in channel order.
  std::string indexes;
  for (const auto& [channel, entries] : chunk_index_) {
    idx.message_index_offsets[channel] = offset_ + indexes.size();
    std::string m;
    Le<uint16_t>(m, channel);
    const size_t a = BeginLength32(m);
    for (const auto& [time, off] : entries) {
      Le<uint64_t>(m, time);
      Le<uint64_t>(m, off);
    }
    EndLength32(m, a);
    Record(indexes, Opcode::kMessageIndex, m);
  }
  idx.message_index_length = indexes.size();
  Emit(indexes);

  chunk_indexes_.push_back(std::move(idx));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
}

void Writer::Close() {
  if (closed_) return;
  FlushChunk();
  closed_ = true;
  // Data End carries the CRC of everything before it (the leading magic included).
  std::string end;
  std::string c;
  Le<uint32_t>(c, data_crc_);
  Record(end, Opcode::kDataEnd, c);
  Emit(end, false);

  const uint64_t summary_start = offset_;
  std::string summary;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, const std::string& bytes) {
    if (bytes.empty()) return;
    groups.push_back({op, summary_start + summary.size(), bytes.size()});
    summary += bytes;
  };
  std::string g;
  for (const auto& s : schemas_) g += SchemaRecord(s);
  group(Opcode::kSchema, g);
  g.clear();
  for (const auto& ch : channels_) g += ChannelRecord(ch);
  group(Opcode::kChannel, g);

  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  c.clear();
  Le<uint64_t>(c, stats_.message_count);
  Le<uint16_t>(c, stats_.schema_count);
  Le<uint32_t>(c, stats_.channel_count);
  Le<uint32_t>(c, stats_.attachment_count);
  Le<uint32_t>(c, stats_.metadata_count);
  Le<uint32_t>(c, stats_.chunk_count);
  Le<uint64_t>(c, stats_.message_start_time);
  Le<uint64_t>(c, stats_.message_end_time);
  const size_t m = BeginLength32(c);
  for (const auto& [channel, count] : stats_.channel_message_counts) {
    Le<uint16_t>(c, channel);
    Le<uint64_t>(c, count);
  }
  EndLength32(c, m);
  g.clear();
  Record(g, Opcode::kStatistics, c);
  group(Opcode::kStatistics, g);

  g.clear();
  for (const auto& idx : chunk_indexes_) {
    c.clear();
    Le<uint64_t>(c, idx.message_start_time);
    Le<uint64_t>(c, idx.message_end_time);
    Le<uint64_t>(c, idx.chunk_start_offset);
    Le<uint64_t>(c, idx.chunk_length);
    const size_t mi = BeginLength32(c);
    for (const auto& [channel, off] : idx.message_index_offsets) {
      Le<uint16_t>(c, channel);
      Le<uint64_t>(c, off);
    }
    EndLength32(c, mi);
    Le<uint64_t>(c, idx.message_index_length);
    Str(c, idx.compression);
    Le<uint64_t>(c, idx.compressed_size);
    Le<uint64_t>(c, idx.uncompressed_size);
    Record(g, Opcode::kChunkIndex, c);
  }
  group(Opcode::kChunkIndex, g);

  const uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& so : groups) {
    c.clear();
    U8(c, static_cast<uint8_t>(so.group_opcode));
    Le<uint64_t>(c, so.group_start);
    Le<uint64_t>(c, so.group_length);
    Record(summary, Opcode::kSummaryOffset, c);
  }
  // Footer: the summary CRC covers the summary, the offsets and the footer up to the CRC itself.
  std::string tail = summary;
  U8(tail, static_cast<uint8_t>(Opcode::kFooter));
  Le<uint64_t>(tail, 8 + 8 + 4);
  Le<uint64_t>(tail, summary_start);  // never empty: Statistics is always there
  Le<uint64_t>(tail, summary_offset_start);
  Le<uint32_t>(tail, io::Crc32(tail.data(), tail.size()));
  tail.append(kMagic, sizeof(kMagic));
  Emit(tail, false);
  out_.flush();
}

}  // namespace meshsense::mcap
