#pragma once
/// The journal's on-disk format, shared by its writer (journal.cc) and its recovery at open
/// (journal_recover.cc): the file header, the record header and its checksum, and the segment
/// files beside the path. The format itself: docs/datapath.md ("Journal format"). Internal to
/// common/io.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace meshsense::io::journal_format {

inline constexpr char kMagic[8] = {'M', 'S', 'J', 'O', 'U', 'R', 'N', '1'};
inline constexpr uint16_t kRecordMagic = 0x5AA5;

/// "journal <path>: <what>: <strerror(errno)>".
std::string Errno(const std::string& what, const std::string& path);

inline uint16_t Load16(const char* p) {
  uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
inline uint32_t Load32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

/// CRC-32C of a record's first four header bytes (magic, length) and its payload.
uint32_t RecordCrc(const char* header4, const char* payload, size_t n);

/// Size of the valid record at data[o], or 0.
size_t ValidAt(const char* data, uint64_t size, uint64_t o, size_t max_payload);

/// pwrite(2) until all of it is written; false on an error.
bool WriteAll(int fd, const char* p, size_t n, uint64_t offset);

/// The 16-byte file header of a journal of `kind`.
void MakeHeader(char* header, uint32_t kind);

/// Empty if the 16 bytes at `h` are the header of a journal of `kind`, else why `file` is refused.
std::string HeaderError(const char* h, uint32_t kind, const std::string& file);

/// Throws unless the file starts with a journal header of `kind` (a file shorter than a header is
/// left to the caller).
void CheckHeader(int fd, uint32_t kind, const std::string& file);

/// Indices >= 1 of the segment files `path.NNNNNN` beside `path`, ascending.
std::vector<uint32_t> ListSegments(const std::string& path);

}  // namespace meshsense::io::journal_format
