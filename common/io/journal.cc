#include "common/io/journal.h"

#include <fcntl.h>
#include <sys/file.h>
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

#include "common/io/journal_format.h"
#include "common/util/thread.h"

namespace meshsense::io {

static_assert(std::endian::native == std::endian::little, "the journal format is little-endian");

using journal_format::Errno;
using journal_format::kRecordMagic;
using journal_format::ListSegments;
using journal_format::Load16;
using journal_format::Load32;
using journal_format::MakeHeader;
using journal_format::RecordCrc;
using journal_format::WriteAll;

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
