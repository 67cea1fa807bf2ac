#include "common/io/journal_format.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "common/io/crc32c.h"
#include "common/io/journal.h"

namespace meshsense::io::journal_format {

std::string Errno(const std::string& what, const std::string& path) {
  return "journal " + path + ": " + what + ": " + std::strerror(errno);
}

uint32_t RecordCrc(const char* header4, const char* payload, size_t n) {
  return Crc32c(payload, n, Crc32c(header4, 4));
}

size_t ValidAt(const char* data, uint64_t size, uint64_t o, size_t max_payload) {
  if (o + Journal::kRecordHeader > size) return 0;
  const char* p = data + o;
  if (Load16(p) != kRecordMagic) return 0;
  const size_t len = Load16(p + 2);
  if (len > max_payload || o + Journal::kRecordHeader + len > size) return 0;
  if (Load32(p + 4) != RecordCrc(p, p + Journal::kRecordHeader, len)) return 0;
  return Journal::kRecordHeader + len;
}

bool WriteAll(int fd, const char* p, size_t n, uint64_t offset) {
  while (n > 0) {
    const ssize_t w = pwrite(fd, p, n, static_cast<off_t>(offset));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
    offset += static_cast<uint64_t>(w);
  }
  return true;
}

void MakeHeader(char* header, uint32_t kind) {
  std::memcpy(header, kMagic, 8);
  std::memcpy(header + 8, &kind, 4);
  const uint32_t hcrc = Crc32c(header, 12);
  std::memcpy(header + 12, &hcrc, 4);
}

std::string HeaderError(const char* h, uint32_t kind, const std::string& file) {
  if (std::memcmp(h, kMagic, 8) != 0)
    return "journal " + file + ": not a meshsense journal (bad magic); refusing to touch it";
  if (const uint32_t k = Load32(h + 8); k != kind || Load32(h + 12) != Crc32c(h, 12))
    return "journal " + file + ": header of another kind (" + std::to_string(k) + ", want " +
           std::to_string(kind) + ") or corrupt; refusing to touch it";
  return {};
}

void CheckHeader(int fd, uint32_t kind, const std::string& file) {
  char h[Journal::kFileHeader];
  const ssize_t n = pread(fd, h, sizeof(h), 0);
  if (n < 0) throw std::runtime_error(Errno("cannot read", file));
  if (n < static_cast<ssize_t>(sizeof(h))) return;
  if (std::string e = HeaderError(h, kind, file); !e.empty()) throw std::runtime_error(e);
}

std::vector<uint32_t> ListSegments(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string prefix = p.filename().string() + ".";
  const std::filesystem::path dir = p.parent_path().empty() ? "." : p.parent_path();
  std::vector<uint32_t> out;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() < prefix.size() + 6 || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 8 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const unsigned long index = std::stoul(digits);
    // Only the names SegmentPath gives (no second spelling of the same index).
    if (index >= 1 && index <= Journal::kMaxSegment &&
        std::filesystem::path(Journal::SegmentPath(path, static_cast<uint32_t>(index)))
                .filename() == name)
      out.push_back(static_cast<uint32_t>(index));
  }
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw std::runtime_error("journal " + path + ": cannot list its directory: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace meshsense::io::journal_format
