#include "common/mcap/reader.h"

#include <zstd.h>

#include <cstring>
#include <map>
#include <set>

#include "common/io/crc32c.h"

namespace meshsense::mcap {

namespace {

[[noreturn]] void Fail(const std::string& what, uint64_t offset) {
  throw FormatError("mcap: " + what + " (at byte " + std::to_string(offset) + ")");
}

// Bounds-checked little-endian reads over one record's content.
class Cursor {
 public:
  Cursor(std::string_view bytes, const char* what, uint64_t offset)
      : b_(bytes), what_(what), offset_(offset) {}
  template <class T>
  T Le() {
    const std::string_view s = Take(sizeof(T));
    T v = 0;
    for (size_t i = 0; i < sizeof(T); ++i)
      v = static_cast<T>(v | static_cast<T>(static_cast<uint8_t>(s[i])) << (8 * i));
    return v;
  }
  std::string_view Take(uint64_t n) {
    if (n > b_.size() - pos_) Fail(std::string(what_) + " truncated", offset_ + pos_);
    std::string_view s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::string Str() { return std::string(Take(Le<uint32_t>())); }
  std::string_view Rest() { return Take(b_.size() - pos_); }
  // A map<uint16, uint64> as MCAP writes one: its byte length, then (key, value) pairs.
  std::map<uint16_t, uint64_t> U16U64Map(const char* what) {
    const std::string_view bytes = Take(Le<uint32_t>());
    Cursor m(bytes, what, offset() - bytes.size());
    std::map<uint16_t, uint64_t> out;
    while (!m.empty()) {
      const auto key = m.Le<uint16_t>();
      out[key] = m.Le<uint64_t>();
    }
    return out;
  }
  bool empty() const { return pos_ == b_.size(); }
  uint64_t offset() const { return offset_ + pos_; }

 private:
  std::string_view b_;
  const char* what_;
  uint64_t offset_;
  size_t pos_ = 0;
};

Schema ParseSchema(std::string_view content, uint64_t offset) {
  Cursor c(content, "Schema", offset);
  Schema s;
  s.id = c.Le<uint16_t>();
  s.name = c.Str();
  s.encoding = c.Str();
  s.data = c.Str();
  if (s.id == 0) Fail("Schema with the reserved id 0", offset);
  return s;
}

Channel ParseChannel(std::string_view content, uint64_t offset) {
  Cursor c(content, "Channel", offset);
  Channel ch;
  ch.id = c.Le<uint16_t>();
  ch.schema_id = c.Le<uint16_t>();
  ch.topic = c.Str();
  ch.message_encoding = c.Str();
  Cursor m(c.Take(c.Le<uint32_t>()), "Channel metadata", c.offset());
  while (!m.empty()) {
    std::string k = m.Str();
    ch.metadata[k] = m.Str();
  }
  return ch;
}

Statistics ParseStatistics(std::string_view content, uint64_t offset) {
  Cursor c(content, "Statistics", offset);
  Statistics s;
  s.message_count = c.Le<uint64_t>();
  s.schema_count = c.Le<uint16_t>();
  s.channel_count = c.Le<uint32_t>();
  s.attachment_count = c.Le<uint32_t>();
  s.metadata_count = c.Le<uint32_t>();
  s.chunk_count = c.Le<uint32_t>();
  s.message_start_time = c.Le<uint64_t>();
  s.message_end_time = c.Le<uint64_t>();
  s.channel_message_counts = c.U16U64Map("Statistics channel counts");
  return s;
}

ChunkIndex ParseChunkIndex(std::string_view content, uint64_t offset) {
  Cursor c(content, "Chunk Index", offset);
  ChunkIndex i;
  i.message_start_time = c.Le<uint64_t>();
  i.message_end_time = c.Le<uint64_t>();
  i.chunk_start_offset = c.Le<uint64_t>();
  i.chunk_length = c.Le<uint64_t>();
  i.message_index_offsets = c.U16U64Map("Chunk Index offsets");
  i.message_index_length = c.Le<uint64_t>();
  i.compression = c.Str();
  i.compressed_size = c.Le<uint64_t>();
  i.uncompressed_size = c.Le<uint64_t>();
  return i;
}

// Calls f(opcode, content, offset of the opcode) for each record of `bytes` (at file offset
// `base`), until f returns false or the bytes end.
template <class F>
void ForEachRecord(std::string_view bytes, uint64_t base, const char* where, F&& f) {
  size_t pos = 0;
  while (pos < bytes.size()) {
    if (bytes.size() - pos < 9)
      Fail(std::string("record header truncated in ") + where, base + pos);
    const auto op = static_cast<uint8_t>(bytes[pos]);
    Cursor len(bytes.substr(pos + 1, 8), "record length", base + pos + 1);
    const uint64_t n = len.Le<uint64_t>();
    if (n > bytes.size() - pos - 9)
      Fail(std::string("record longer than the ") + where + " holds", base + pos);
    if (!f(op, bytes.substr(pos + 9, n), base + pos)) return;
    pos += 9 + n;
  }
}

}  // namespace

Reader::Reader(std::string_view file, ReaderLimits limits) : file_(file), limits_(limits) {
  constexpr size_t kMagicSize = sizeof(kMagic), kFooterSize = 1 + 8 + 8 + 8 + 4;
  if (file_.size() < kMagicSize + 9 + kFooterSize + kMagicSize ||
      file_.substr(0, kMagicSize) != std::string_view(kMagic, kMagicSize))
    Fail("not an MCAP file (magic)", 0);
  if (file_.substr(file_.size() - kMagicSize) != std::string_view(kMagic, kMagicSize))
    Fail("no trailing magic (truncated file?)", file_.size() - kMagicSize);
  // Header: the first record.
  if (static_cast<uint8_t>(file_[kMagicSize]) != static_cast<uint8_t>(Opcode::kHeader))
    Fail("first record is not a Header", kMagicSize);
  bool header = false;
  ForEachRecord(file_.substr(kMagicSize), kMagicSize, "file",
                [&](uint8_t, std::string_view content, uint64_t offset) {
                  Cursor c(content, "Header", offset);
                  profile_ = c.Str();
                  library_ = c.Str();
                  header = true;
                  return false;
                });
  if (!header) Fail("no Header", kMagicSize);
  // Footer.
  data_end_ = file_.size() - kMagicSize - kFooterSize;
  Cursor f(file_.substr(data_end_, kFooterSize), "Footer", data_end_);
  if (f.Le<uint8_t>() != static_cast<uint8_t>(Opcode::kFooter) || f.Le<uint64_t>() != 20)
    Fail("no Footer before the trailing magic", data_end_);
  summary_start_ = f.Le<uint64_t>();
  summary_offset_start_ = f.Le<uint64_t>();
  const uint32_t summary_crc = f.Le<uint32_t>();
  if (summary_start_ != 0) {
    if (summary_start_ < kMagicSize || summary_start_ > data_end_)
      Fail("summary start outside the file", data_end_);
    if (summary_offset_start_ != 0 &&
        (summary_offset_start_ < summary_start_ || summary_offset_start_ > data_end_))
      Fail("summary offset start outside the summary", data_end_);
    if (summary_crc != 0) {
      const uint64_t n = data_end_ + kFooterSize - 4 - summary_start_;
      if (io::Crc32(file_.data() + summary_start_, n) != summary_crc)
        Fail("summary CRC mismatch", summary_start_);
    }
    ReadSummary();
  }
}

void Reader::ReadSummary() {
  const uint64_t end = summary_offset_start_ != 0 ? summary_offset_start_ : data_end_;
  ForEachRecord(file_.substr(summary_start_, end - summary_start_), summary_start_, "summary",
                [&](uint8_t op, std::string_view content, uint64_t offset) {
                  switch (static_cast<Opcode>(op)) {
                    case Opcode::kSchema: {
                      Schema s = ParseSchema(content, offset);
                      schemas_[s.id] = std::move(s);
                      break;
                    }
                    case Opcode::kChannel: {
                      Channel ch = ParseChannel(content, offset);
                      channels_[ch.id] = std::move(ch);
                      break;
                    }
                    case Opcode::kStatistics:
                      statistics_ = ParseStatistics(content, offset);
                      break;
                    case Opcode::kChunkIndex:
                      chunk_indexes_.push_back(ParseChunkIndex(content, offset));
                      break;
                    default:  // attachment / metadata indexes, unknown records: not ours
                      break;
                  }
                  return true;
                });
  if (summary_offset_start_ == 0) return;
  ForEachRecord(file_.substr(summary_offset_start_, data_end_ - summary_offset_start_),
                summary_offset_start_, "summary offsets",
                [&](uint8_t op, std::string_view content, uint64_t offset) {
                  if (op != static_cast<uint8_t>(Opcode::kSummaryOffset)) return true;
                  Cursor c(content, "Summary Offset", offset);
                  SummaryOffset so;
                  so.group_opcode = static_cast<Opcode>(c.Le<uint8_t>());
                  so.group_start = c.Le<uint64_t>();
                  so.group_length = c.Le<uint64_t>();
                  if (so.group_start < summary_start_ || so.group_start > summary_offset_start_ ||
                      so.group_length > summary_offset_start_ - so.group_start ||
                      (so.group_length > 0 && static_cast<uint8_t>(file_[so.group_start]) !=
                                                  static_cast<uint8_t>(so.group_opcode)))
                    Fail("Summary Offset does not point at its group", offset);
                  summary_offsets_.push_back(so);
                  return true;
                });
}

void Reader::OnRecord(uint8_t op, std::string_view content, uint64_t offset, bool in_chunk) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::kSchema: {
      Schema s = ParseSchema(content, offset);
      auto it = schemas_.find(s.id);
      if (it != schemas_.end() && (it->second.name != s.name || it->second.data != s.data))
        Fail("Schema " + std::to_string(s.id) + " redefined differently", offset);
      schemas_[s.id] = std::move(s);
      return;
    }
    case Opcode::kChannel: {
      Channel ch = ParseChannel(content, offset);
      if (ch.schema_id != 0 && !schemas_.count(ch.schema_id))
        Fail("Channel " + std::to_string(ch.id) + " names an unknown schema", offset);
      auto it = channels_.find(ch.id);
      if (it != channels_.end() &&
          (it->second.topic != ch.topic || it->second.schema_id != ch.schema_id))
        Fail("Channel " + std::to_string(ch.id) + " redefined differently", offset);
      channels_[ch.id] = std::move(ch);
      return;
    }
    case Opcode::kMessage: {
      Cursor c(content, "Message", offset);
      MessageView m;
      const auto channel = c.Le<uint16_t>();
      m.sequence = c.Le<uint32_t>();
      m.log_time = c.Le<uint64_t>();
      m.publish_time = c.Le<uint64_t>();
      m.data = c.Rest();
      auto it = channels_.find(channel);
      if (it == channels_.end())
        Fail("Message on channel " + std::to_string(channel) + " before its Channel", offset);
      m.channel = &it->second;
      ++messages_;
      if (*on_message_) (*on_message_)(m);
      return;
    }
    case Opcode::kChunk:
      if (in_chunk) Fail("Chunk inside a chunk", offset);
      ReadChunk(content, offset);
      return;
    case Opcode::kHeader:
    case Opcode::kFooter:
    case Opcode::kMessageIndex:
    case Opcode::kChunkIndex:
    case Opcode::kAttachment:
    case Opcode::kAttachmentIndex:
    case Opcode::kStatistics:
    case Opcode::kMetadata:
    case Opcode::kMetadataIndex:
    case Opcode::kSummaryOffset:
    case Opcode::kDataEnd:
      if (in_chunk) Fail("record " + std::to_string(op) + " inside a chunk", offset);
      return;  // not needed to read messages
  }
  // Unknown opcodes are skipped (the specification reserves them for extensions).
}

void Reader::ReadChunk(std::string_view content, uint64_t offset) {
  Cursor c(content, "Chunk", offset);
  const uint64_t start_time = c.Le<uint64_t>(), end_time = c.Le<uint64_t>();
  const uint64_t size = c.Le<uint64_t>();
  const uint32_t crc = c.Le<uint32_t>();
  const std::string compression = c.Str();
  const std::string_view records = c.Take(c.Le<uint64_t>());
  if (size > limits_.max_chunk_bytes)
    Fail("chunk of " + std::to_string(size) + " bytes exceeds the limit", offset);
  std::string_view plain;
  if (compression.empty()) {
    if (records.size() != size) Fail("uncompressed chunk size mismatch", offset);
    plain = records;
  } else if (compression == "zstd") {
    chunk_buffer_.resize(size);
    const size_t n = ZSTD_decompress(chunk_buffer_.data(), size, records.data(), records.size());
    if (ZSTD_isError(n) || n != size) Fail("zstd chunk does not decompress to its size", offset);
    plain = chunk_buffer_;
  } else {
    Fail("unsupported chunk compression '" + compression + "'", offset);
  }
  if (crc != 0 && io::Crc32(plain.data(), plain.size()) != crc) Fail("chunk CRC mismatch", offset);
  // Offsets inside a chunk count from the start of its uncompressed records.
  ForEachRecord(plain, 0, "chunk", [&](uint8_t op, std::string_view rec, uint64_t at) {
    if (op == static_cast<uint8_t>(Opcode::kMessage) && rec.size() >= 14) {
      Cursor t(rec.substr(6, 8), "Message", at);
      const uint64_t log_time = t.Le<uint64_t>();
      if (log_time < start_time || log_time > end_time)
        Fail("message log time outside its chunk's range", offset);
    }
    OnRecord(op, rec, at, true);
    return true;
  });
  chunks_seen_.push_back(offset);
}

uint64_t Reader::ReadMessages(const std::function<void(const MessageView&)>& on_message) {
  on_message_ = &on_message;
  messages_ = 0;
  chunks_seen_.clear();
  const uint64_t end = summary_start_ != 0 ? summary_start_ : data_end_;
  const uint64_t start = sizeof(kMagic);
  bool data_end = false;
  ForEachRecord(file_.substr(start, end - start), start, "data section",
                [&](uint8_t op, std::string_view content, uint64_t offset) {
                  if (op == static_cast<uint8_t>(Opcode::kDataEnd)) {
                    Cursor c(content, "Data End", offset);
                    const uint32_t crc = c.Le<uint32_t>();
                    if (crc != 0 && io::Crc32(file_.data(), offset) != crc)
                      Fail("data section CRC mismatch", offset);
                    data_end = true;
                    return false;
                  }
                  OnRecord(op, content, offset, false);
                  return true;
                });
  on_message_ = nullptr;
  if (!data_end) Fail("no Data End record", end);
  if (statistics_ && statistics_->message_count != messages_)
    Fail("Statistics count " + std::to_string(statistics_->message_count) + " messages, the file " +
             std::to_string(messages_),
         summary_start_);
  const std::set<uint64_t> seen(chunks_seen_.begin(), chunks_seen_.end());
  for (const auto& idx : chunk_indexes_)
    if (!seen.count(idx.chunk_start_offset))
      Fail("Chunk Index points at no chunk", idx.chunk_start_offset);
  return messages_;
}

}  // namespace meshsense::mcap
