#include "common/io/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "common/io/crc32c.h"
#include "common/util/thread.h"

namespace meshsense::io {

static_assert(std::endian::native == std::endian::little, "the journal format is little-endian");

namespace {

constexpr char kMagic[8] = {'M', 'S', 'J', 'O', 'U', 'R', 'N', '1'};
constexpr uint16_t kRecordMagic = 0x5AA5;

std::string Errno(const std::string& what, const std::string& path) {
  return "journal " + path + ": " + what + ": " + std::strerror(errno);
}

uint16_t Load16(const char* p) {
  uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
uint32_t Load32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

uint32_t RecordCrc(const char* header4, const char* payload, size_t n) {
  return Crc32c(payload, n, Crc32c(header4, 4));
}

// Size of the valid record at data[o], or 0.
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

// Throws unless the file starts with a journal header of `kind` (a file shorter than a header is
// left to the caller).
void CheckHeader(int fd, uint32_t kind, const std::string& file) {
  char h[Journal::kFileHeader];
  const ssize_t n = pread(fd, h, sizeof(h), 0);
  if (n < 0) throw std::runtime_error(Errno("cannot read", file));
  if (n < static_cast<ssize_t>(sizeof(h))) return;
  if (std::memcmp(h, kMagic, 8) != 0)
    throw std::runtime_error("journal " + file +
                             ": not a meshsense journal (bad magic); refusing to touch it");
  if (const uint32_t k = Load32(h + 8); k != kind || Load32(h + 12) != Crc32c(h, 12))
    throw std::runtime_error("journal " + file + ": header of another kind (" + std::to_string(k) +
                             ", want " + std::to_string(kind) +
                             ") or corrupt; refusing to touch it");
}

// Indices >= 1 of the segment files `path.NNNNNN` beside `path`, ascending.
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

}  // namespace

std::string DefaultDataDir() {
  const char* s = std::getenv("STATE_DIRECTORY");
  if (s && *s) {
    std::string dirs = s;
    return dirs.substr(0, dirs.find(':'));
  }
  return "/var/lib/meshsense";
}

std::string Journal::SegmentPath(const std::string& path, uint32_t index) {
  if (index == 0) return path;
  char suffix[16];
  std::snprintf(suffix, sizeof(suffix), ".%06u", index);
  return path + suffix;
}

void Journal::Remove(const std::string& path) {
  for (uint32_t i : ListSegments(path)) ::unlink(SegmentPath(path, i).c_str());
  ::unlink(path.c_str());
}

Journal::Journal(JournalOptions options, const RecordFn& on_record) : options_(std::move(options)) {
  if (options_.path.empty()) throw std::runtime_error("journal: no path given");
  if (options_.max_record_bytes > 0xffff)
    throw std::runtime_error("journal: records are limited to 65535 bytes");
  if (options_.segment_bytes < kFileHeader + RecordBytes(options_.max_record_bytes) ||
      options_.segment_bytes > kInSegmentMask)
    throw std::runtime_error("journal " + options_.path + ": segment_bytes " +
                             std::to_string(options_.segment_bytes) +
                             " must hold a header and one largest record and be below 2^40");
  if (options_.retain_segments < 0 || options_.retain_segments == 1)
    throw std::runtime_error("journal " + options_.path +
                             ": retain_segments must be 0 (keep all) or at least 2");
  const std::filesystem::path parent = std::filesystem::path(options_.path).parent_path();
  dir_ = parent.empty() ? "." : parent.string();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error("journal " + options_.path +
                               ": cannot create its directory: " + ec.message());
  }
  lock_fd_ = ::open(options_.path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw std::runtime_error(Errno("cannot open", options_.path));
  if (flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string msg = errno == EWOULDBLOCK
                                ? "journal " + options_.path + ": in use by another process"
                                : Errno("cannot lock", options_.path);
    ::close(lock_fd_);
    throw std::runtime_error(msg);
  }
  try {
    Recover(on_record);
  } catch (...) {
    CloseAll();
    throw;
  }
  tail_seg_ = cur_seg_;
  tail_end_ = written_end_;
  end_ = Logical(tail_seg_, tail_end_);
  flushed_ = synced_ = Logical(cur_seg_, written_end_);
  queue_.reserve(64 * 1024);
  splits_.reserve(8);
  if (options_.sync_interval_s > 0)
    sync_thread_ = StartThread("journal-sync", ThreadPolicy::kExit, [this] { SyncThread(); });
}

Journal::~Journal() {
  Flush();
  if (sync_thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(sync_mutex_);
      stop_ = true;
    }
    sync_cv_.notify_all();
    sync_thread_.join();
  }
  Sync();
  CloseAll();
}

void Journal::CloseAll() {
  if (read_fd_ >= 0) ::close(read_fd_);
  if (fd_ >= 0 && fd_ != lock_fd_) ::close(fd_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
  read_fd_ = fd_ = lock_fd_ = -1;
}

bool Journal::WriteHeader(int fd) const {
  char header[kFileHeader];
  MakeHeader(header, options_.kind);
  return ftruncate(fd, 0) == 0 && WriteAll(fd, header, kFileHeader, 0) && fdatasync(fd) == 0;
}

bool Journal::SyncDir() const {
  const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return false;
  const bool ok = fsync(dfd) == 0;
  ::close(dfd);
  return ok;
}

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
  if (std::memcmp(data, kMagic, 8) != 0) {
    munmap(map, size);
    throw std::runtime_error("journal " + file +
                             ": not a meshsense journal (bad magic); refusing to touch it");
  }
  if (const uint32_t kind = Load32(data + 8);
      kind != options_.kind || Load32(data + 12) != Crc32c(data, 12)) {
    munmap(map, size);
    throw std::runtime_error("journal " + file + ": header of another kind (" +
                             std::to_string(kind) + ", want " + std::to_string(options_.kind) +
                             ") or corrupt; refusing to touch it");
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

uint64_t Journal::Append(const void* payload, size_t size) {
  if (size > options_.max_record_bytes) size = options_.max_record_bytes;
  const uint64_t bytes = kRecordHeader + size;
  // Rotate when this record would make a segment that already holds something too large.
  if (tail_end_ > kFileHeader && tail_end_ + bytes > options_.segment_bytes &&
      tail_seg_ < kMaxSegment) {
    ++tail_seg_;
    tail_end_ = kFileHeader;
    splits_.push_back({queue_.size(), tail_seg_});
  }
  const uint64_t offset = Logical(tail_seg_, tail_end_);
  const size_t at = queue_.size();
  queue_.resize(at + bytes);
  char* p = queue_.data() + at;
  const uint16_t magic = kRecordMagic, len = static_cast<uint16_t>(size);
  std::memcpy(p, &magic, 2);
  std::memcpy(p + 2, &len, 2);
  std::memcpy(p + kRecordHeader, payload, size);
  const uint32_t crc = RecordCrc(p, p + kRecordHeader, size);
  std::memcpy(p + 4, &crc, 4);
  tail_end_ += bytes;
  end_ = Logical(tail_seg_, tail_end_);
  return offset;
}

bool Journal::Flush() {
  if (queue_.empty() && splits_.empty()) return true;
  size_t pos = 0, rotated = 0;
  bool ok = true;
  for (size_t i = 0; i <= splits_.size(); ++i) {
    const size_t stop = i < splits_.size() ? splits_[i].at : queue_.size();
    if (stop > pos) {
      if (!WriteAll(fd_, queue_.data() + pos, stop - pos, written_end_)) {
        ok = false;
        break;
      }
      written_end_ += stop - pos;
      pos = stop;
      flushed_.store(Logical(cur_seg_, written_end_));
    }
    if (i < splits_.size()) {
      if (!Rotate(splits_[i].segment)) {
        ok = false;
        break;
      }
      rotated = i + 1;
    }
  }
  if (pos == queue_.size()) {
    queue_.clear();
  } else if (pos > 0) {
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(pos));
  }
  splits_.erase(splits_.begin(), splits_.begin() + static_cast<std::ptrdiff_t>(rotated));
  for (Split& s : splits_) s.at -= pos;
  if (!ok) {
    io_errors_.fetch_add(1);
    return false;
  }
  if (options_.sync_interval_s <= 0 && !Sync()) return false;
  // Deleting after the new segment's records were written (and synced, in that mode).
  if (options_.retain_segments > 0 &&
      retained_.size() > static_cast<size_t>(options_.retain_segments))
    ApplyRetention();
  return true;
}

bool Journal::Rotate(uint32_t segment) {
  {
    // The old segment whole on stable storage before anything goes to the new one.
    std::lock_guard<std::mutex> lock(io_mutex_);
    const uint64_t f = flushed_.load();
    if (synced_.load() < f) {
      if (fdatasync(fd_) != 0) return false;
      synced_.store(f);
      syncs_.fetch_add(1);
    }
  }
  const std::string file = SegmentPath(options_.path, segment);
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  if (!WriteHeader(fd) || !SyncDir()) {
    ::close(fd);
    return false;
  }
  const uint32_t old_seg = cur_seg_;
  const int old_fd = fd_;
  {
    std::lock_guard<std::mutex> lock(io_mutex_);
    fd_ = fd;
    cur_seg_ = segment;
    written_end_ = kFileHeader;
    flushed_.store(Logical(segment, kFileHeader));
    synced_.store(Logical(segment, kFileHeader));
  }
  retained_.push_back(segment);
  ++rotations_;
  // The old segment stays readable through the read descriptor (segment 0 through the lock).
  if (old_fd != lock_fd_) {
    if (read_fd_ >= 0) ::close(read_fd_);
    read_fd_ = old_fd;
    read_seg_ = old_seg;
  }
  return true;
}

bool Journal::DeleteSegment(uint32_t segment) {
  // Segment 0 carries the lock: cut to its header instead of unlinked.
  if (segment == 0)
    return ftruncate(lock_fd_, static_cast<off_t>(kFileHeader)) == 0 && fdatasync(lock_fd_) == 0;
  return ::unlink(SegmentPath(options_.path, segment).c_str()) == 0 || errno == ENOENT;
}

void Journal::ApplyRetention() {
  if (options_.retain_segments <= 0) return;
  const size_t keep = static_cast<size_t>(options_.retain_segments);
  bool deleted = false;
  while (retained_.size() > keep && retained_.front() != cur_seg_) {
    const uint32_t s = retained_.front();
    if (!DeleteSegment(s)) {
      io_errors_.fetch_add(1);
      break;
    }
    if (read_fd_ >= 0 && read_seg_ == s) {
      ::close(read_fd_);
      read_fd_ = -1;
    }
    retained_.pop_front();
    ++deleted_;
    deleted = true;
  }
  if (deleted) SyncDir();
}

bool Journal::Sync() {
  std::lock_guard<std::mutex> lock(io_mutex_);
  const uint64_t f = flushed_.load();
  if (synced_.load() >= f) return true;
  if (fdatasync(fd_) != 0) {
    io_errors_.fetch_add(1);
    return false;
  }
  synced_.store(f);
  syncs_.fetch_add(1);
  return true;
}

void Journal::SyncThread() {
  const auto period = std::chrono::duration<double>(options_.sync_interval_s);
  std::unique_lock<std::mutex> lock(sync_mutex_);
  while (!stop_) {
    sync_cv_.wait_for(lock, period, [this] { return stop_; });
    if (stop_) break;
    lock.unlock();
    Sync();
    lock.lock();
  }
}

int Journal::ReadFd(uint32_t segment) const {
  if (segment == cur_seg_) return fd_;
  if (segment == 0) return lock_fd_;
  if (read_fd_ >= 0 && read_seg_ == segment) return read_fd_;
  const int fd = ::open(SegmentPath(options_.path, segment).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  if (read_fd_ >= 0) ::close(read_fd_);
  read_fd_ = fd;
  read_seg_ = segment;
  return fd;
}

size_t Journal::ReadAt(uint64_t offset, void* out, size_t cap) const {
  const uint32_t seg = SegmentOf(offset);
  const uint64_t in = InSegment(offset);
  if (in < kFileHeader) return 0;
  // Still queued? The piece of the queue that holds that segment's unwritten records.
  const char* piece = nullptr;
  uint64_t at = 0, avail = 0;
  if (seg == cur_seg_ && in >= written_end_) {
    piece = queue_.data();
    avail = splits_.empty() ? queue_.size() : splits_[0].at;
    at = in - written_end_;
  } else if (seg > cur_seg_) {
    size_t i = 0;
    while (i < splits_.size() && splits_[i].segment != seg) ++i;
    if (i == splits_.size()) return 0;
    piece = queue_.data() + splits_[i].at;
    avail = (i + 1 < splits_.size() ? splits_[i + 1].at : queue_.size()) - splits_[i].at;
    at = in - kFileHeader;
  }
  char header[kRecordHeader];
  int fd = -1;
  if (piece) {
    if (at + kRecordHeader > avail) return 0;
    std::memcpy(header, piece + at, kRecordHeader);
  } else {
    // On disk: only in a retained segment (a deleted one reads as nothing).
    if (!std::binary_search(retained_.begin(), retained_.end(), seg)) return 0;
    fd = ReadFd(seg);
    if (fd < 0 || pread(fd, header, kRecordHeader, static_cast<off_t>(in)) !=
                      static_cast<ssize_t>(kRecordHeader))
      return 0;
  }
  if (Load16(header) != kRecordMagic) return 0;
  const size_t len = Load16(header + 2);
  if (len > cap || len > options_.max_record_bytes) return 0;
  if (piece) {
    if (at + kRecordHeader + len > avail) return 0;
    std::memcpy(out, piece + at + kRecordHeader, len);
  } else if (pread(fd, out, len, static_cast<off_t>(in + kRecordHeader)) !=
             static_cast<ssize_t>(len)) {
    return 0;
  }
  if (Load32(header + 4) != RecordCrc(header, static_cast<const char*>(out), len)) return 0;
  return len;
}

}  // namespace meshsense::io
