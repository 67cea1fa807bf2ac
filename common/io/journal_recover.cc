// Recovery at open (docs/datapath.md "Journal format"): which segments there are, each one's
// records replayed, a torn tail cut and a corrupt region skipped.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <stdexcept>

#include "common/io/journal.h"
#include "common/io/journal_format.h"

namespace meshsense::io {

using journal_format::CheckHeader;
using journal_format::Errno;
using journal_format::HeaderError;
using journal_format::ListSegments;
using journal_format::ValidAt;

void Journal::Recover(const RecordFn& on_record) {
  std::vector<uint32_t> found = ListSegments(options_.path);
  struct stat st {};
  if (fstat(lock_fd_, &st) != 0) throw std::runtime_error(Errno("cannot stat", options_.path));
  const uint64_t size0 = static_cast<uint64_t>(st.st_size);
  if (size0 < kFileHeader && !found.empty()) {
    // The file at the path is never removed nor cut below its header once there are newer
    // segments: someone deleted it, which (as before segments) deletes the journal. Its other
    // segments are not replayed; they are renamed aside (kept for analysis, never read again).
    for (uint32_t s : found) {
      const std::string file = SegmentPath(options_.path, s);
      if (::rename(file.c_str(), (file + ".orphaned").c_str()) != 0)
        throw std::runtime_error(Errno("cannot rename an orphaned segment", file));
      ++recovery_.orphaned_segments;
    }
    found.clear();
    SyncDir();
  }
  // A file of another kind, or not a journal, anywhere: refused before anything is written or
  // deleted.
  CheckHeader(lock_fd_, options_.kind, options_.path);
  for (uint32_t s : found) {
    const std::string file = SegmentPath(options_.path, s);
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(Errno("cannot open", file));
    try {
      CheckHeader(fd, options_.kind, file);
    } catch (...) {
      ::close(fd);
      throw;
    }
    ::close(fd);
  }
  if (found.empty()) {
    // One file: a journal from before segments existed, or one that never rotated. Segment 0.
    recovery_.created = size0 < kFileHeader;
    retained_.push_back(0);
  } else {
    // Segment 0 is kept as the lock even after retention dropped it: then it is only a header.
    if (size0 > kFileHeader) retained_.push_back(0);
    retained_.insert(retained_.end(), found.begin(), found.end());
  }
  cur_seg_ = retained_.back();
  // A rotation that did not get to delete, or fewer segments configured than there are.
  ApplyRetention();
  for (size_t i = 0; i < retained_.size(); ++i) {
    const uint32_t s = retained_[i];
    const bool last = i + 1 == retained_.size();
    const std::string file = SegmentPath(options_.path, s);
    int fd = s == 0 ? lock_fd_ : ::open(file.c_str(), (last ? O_RDWR : O_RDONLY) | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(Errno("cannot open", file));
    if (last) fd_ = fd;
    try {
      RecoverSegment(fd, s, last, on_record);
    } catch (...) {
      if (!last && fd != lock_fd_) ::close(fd);
      throw;
    }
    if (!last && fd != lock_fd_) ::close(fd);
  }
}

void Journal::RecoverSegment(int fd, uint32_t index, bool last, const RecordFn& on_record) {
  const std::string file = SegmentPath(options_.path, index);
  struct stat st {};
  if (fstat(fd, &st) != 0) throw std::runtime_error(Errno("cannot stat", file));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  ++recovery_.segments;

  if (size < kFileHeader) {
    if (!last) {
      // Shorter than a header but followed by other segments: not something a rotation leaves
      // (it syncs the header before the next segment exists). Skip it as corrupt, untouched.
      recovery_.corrupt_bytes += size;
      if (size > 0) ++recovery_.corrupt_regions;
      return;
    }
    // New, or torn while its header was being written: start afresh.
    recovery_.torn_bytes += size;
    if (!WriteHeader(fd)) throw std::runtime_error(Errno("cannot write its header", file));
    // Make the new file's directory entry durable too.
    SyncDir();
    written_end_ = kFileHeader;
    return;
  }

  void* map = mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  if (map == MAP_FAILED) throw std::runtime_error(Errno("cannot map", file));
  const char* data = static_cast<const char*>(map);
  if (std::string e = HeaderError(data, options_.kind, file); !e.empty()) {
    munmap(map, size);
    throw std::runtime_error(e);
  }
  uint64_t o = kFileHeader;
  uint64_t cut = size;
  try {
    while (o < size) {
      const size_t n = ValidAt(data, size, o, options_.max_record_bytes);
      if (n > 0) {
        ++recovery_.records;
        if (on_record) on_record(Logical(index, o), data + o + kRecordHeader, n - kRecordHeader);
        o += n;
        continue;
      }
      // Not a record here: the next valid one starts a region of corruption; none means a torn
      // tail, which only the segment being written can have (a rotation synced the others
      // whole): in an older segment the rest is a corrupt region, left as it is.
      uint64_t p = o + 1;
      for (; p + kRecordHeader <= size; ++p)
        if (static_cast<unsigned char>(data[p]) == 0xA5 &&
            static_cast<unsigned char>(data[p + 1]) == 0x5A &&
            ValidAt(data, size, p, options_.max_record_bytes) > 0)
          break;
      if (p + kRecordHeader > size) {
        if (last) {
          cut = o;
        } else {
          recovery_.corrupt_bytes += size - o;
          ++recovery_.corrupt_regions;
        }
        break;
      }
      recovery_.corrupt_bytes += p - o;
      ++recovery_.corrupt_regions;
      o = p;
    }
  } catch (...) {
    munmap(map, size);
    throw;
  }
  munmap(map, size);
  if (!last) return;
  if (cut < size) {
    recovery_.torn_bytes += size - cut;
    if (ftruncate(fd, static_cast<off_t>(cut)) != 0 || fdatasync(fd) != 0)
      throw std::runtime_error(Errno("cannot cut its torn tail", file));
  }
  written_end_ = cut;
}

}  // namespace meshsense::io
