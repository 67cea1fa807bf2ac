#include "common/io/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <chrono>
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

}  // namespace

std::string DefaultDataDir() {
  const char* s = std::getenv("STATE_DIRECTORY");
  if (s && *s) {
    std::string dirs = s;
    return dirs.substr(0, dirs.find(':'));
  }
  return "/var/lib/meshsense";
}

Journal::Journal(JournalOptions options, const RecordFn& on_record) : options_(std::move(options)) {
  if (options_.path.empty()) throw std::runtime_error("journal: no path given");
  if (options_.max_record_bytes > 0xffff)
    throw std::runtime_error("journal: records are limited to 65535 bytes");
  const std::filesystem::path parent = std::filesystem::path(options_.path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error("journal " + options_.path +
                               ": cannot create its directory: " + ec.message());
  }
  fd_ = ::open(options_.path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(Errno("cannot open", options_.path));
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string msg = errno == EWOULDBLOCK
                                ? "journal " + options_.path + ": in use by another process"
                                : Errno("cannot lock", options_.path);
    ::close(fd_);
    throw std::runtime_error(msg);
  }
  try {
    Recover(on_record);
  } catch (...) {
    ::close(fd_);
    throw;
  }
  end_ = written_end_;
  flushed_ = synced_ = written_end_;
  queue_.reserve(64 * 1024);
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
  if (fd_ >= 0) ::close(fd_);
}

void Journal::Recover(const RecordFn& on_record) {
  struct stat st {};
  if (fstat(fd_, &st) != 0) throw std::runtime_error(Errno("cannot stat", options_.path));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  char header[kFileHeader];
  std::memcpy(header, kMagic, 8);
  std::memcpy(header + 8, &options_.kind, 4);
  const uint32_t hcrc = Crc32c(header, 12);
  std::memcpy(header + 12, &hcrc, 4);

  if (size < kFileHeader) {
    // New, or torn while its header was being written: start afresh.
    recovery_.created = true;
    recovery_.torn_bytes = size;
    if (ftruncate(fd_, 0) != 0 || !WriteAll(fd_, header, kFileHeader, 0) || fdatasync(fd_) != 0)
      throw std::runtime_error(Errno("cannot write its header", options_.path));
    // Make the new file's directory entry durable too.
    const std::string dir = std::filesystem::path(options_.path).parent_path().string();
    const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      fsync(dfd);
      ::close(dfd);
    }
    written_end_ = kFileHeader;
    return;
  }

  void* map = mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd_, 0);
  if (map == MAP_FAILED) throw std::runtime_error(Errno("cannot map", options_.path));
  const char* data = static_cast<const char*>(map);
  if (std::memcmp(data, kMagic, 8) != 0) {
    munmap(map, size);
    throw std::runtime_error("journal " + options_.path +
                             ": not a meshsense journal (bad magic); refusing to touch it");
  }
  if (const uint32_t kind = Load32(data + 8);
      kind != options_.kind || Load32(data + 12) != Crc32c(data, 12)) {
    munmap(map, size);
    throw std::runtime_error("journal " + options_.path + ": header of another kind (" +
                             std::to_string(kind) + ", want " + std::to_string(options_.kind) +
                             ") or corrupt; refusing to touch it");
  }
  uint64_t o = kFileHeader;
  uint64_t cut = size;
  while (o < size) {
    const size_t n = ValidAt(data, size, o, options_.max_record_bytes);
    if (n > 0) {
      ++recovery_.records;
      if (on_record) on_record(o, data + o + kRecordHeader, n - kRecordHeader);
      o += n;
      continue;
    }
    // Not a record here: the next valid one starts a region of corruption; none means a torn
    // tail.
    uint64_t p = o + 1;
    for (; p + kRecordHeader <= size; ++p)
      if (static_cast<unsigned char>(data[p]) == 0xA5 &&
          static_cast<unsigned char>(data[p + 1]) == 0x5A &&
          ValidAt(data, size, p, options_.max_record_bytes) > 0)
        break;
    if (p + kRecordHeader > size) {
      cut = o;
      break;
    }
    recovery_.corrupt_bytes += p - o;
    ++recovery_.corrupt_regions;
    o = p;
  }
  munmap(map, size);
  if (cut < size) {
    recovery_.torn_bytes = size - cut;
    if (ftruncate(fd_, static_cast<off_t>(cut)) != 0 || fdatasync(fd_) != 0)
      throw std::runtime_error(Errno("cannot cut its torn tail", options_.path));
  }
  written_end_ = cut;
}

uint64_t Journal::Append(const void* payload, size_t size) {
  if (size > options_.max_record_bytes) size = options_.max_record_bytes;
  const uint64_t offset = end_;
  const size_t at = queue_.size();
  queue_.resize(at + kRecordHeader + size);
  char* p = queue_.data() + at;
  const uint16_t magic = kRecordMagic, len = static_cast<uint16_t>(size);
  std::memcpy(p, &magic, 2);
  std::memcpy(p + 2, &len, 2);
  std::memcpy(p + kRecordHeader, payload, size);
  const uint32_t crc = RecordCrc(p, p + kRecordHeader, size);
  std::memcpy(p + 4, &crc, 4);
  end_ += kRecordHeader + size;
  return offset;
}

bool Journal::Flush() {
  if (queue_.empty()) return true;
  if (!WriteAll(fd_, queue_.data(), queue_.size(), written_end_)) {
    io_errors_.fetch_add(1);
    return false;
  }
  written_end_ += queue_.size();
  queue_.clear();
  flushed_.store(written_end_);
  if (options_.sync_interval_s <= 0) return Sync();
  return true;
}

bool Journal::Sync() {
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

size_t Journal::ReadAt(uint64_t offset, void* out, size_t cap) const {
  char header[kRecordHeader];
  const bool queued = offset >= written_end_;
  if (queued) {
    const uint64_t at = offset - written_end_;
    if (at + kRecordHeader > queue_.size()) return 0;
    std::memcpy(header, queue_.data() + at, kRecordHeader);
  } else if (pread(fd_, header, kRecordHeader, static_cast<off_t>(offset)) !=
             static_cast<ssize_t>(kRecordHeader)) {
    return 0;
  }
  if (Load16(header) != kRecordMagic) return 0;
  const size_t len = Load16(header + 2);
  if (len > cap || len > options_.max_record_bytes) return 0;
  if (queued) {
    const uint64_t at = offset - written_end_ + kRecordHeader;
    if (at + len > queue_.size()) return 0;
    std::memcpy(out, queue_.data() + at, len);
  } else if (pread(fd_, out, len, static_cast<off_t>(offset + kRecordHeader)) !=
             static_cast<ssize_t>(len)) {
    return 0;
  }
  if (Load32(header + 4) != RecordCrc(header, static_cast<const char*>(out), len)) return 0;
  return len;
}

}  // namespace meshsense::io
