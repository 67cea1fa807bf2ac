#pragma once
/// An append-only journal of small records: a checksum per record, writes batched into one
/// write(2) per Flush(), fdatasync batched on a background thread, and recovery at open that cuts
/// a torn tail (a record the process did not finish writing) and skips a corrupt region in the
/// middle (bit rot) without losing the valid records after it. Format: docs/datapath.md.
///
/// Durability ladder: Append() queues in memory; after Flush() the record is in the kernel and
/// survives a crash of this process (SIGKILL); after the next background sync (at most
/// `sync_interval_s` later) it survives a power cut too.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace meshsense::io {

struct JournalOptions {
  std::string path;
  /// Application tag in the file header (a journal of another kind is refused at open).
  uint32_t kind = 0;
  /// Background fdatasync period [s] while there is unsynced data; 0: sync in every Flush().
  double sync_interval_s = 0.2;
  /// Largest payload accepted [bytes].
  size_t max_record_bytes = 1024;
};

/// What recovery found at open.
struct JournalRecovery {
  bool created = false;          ///< the file was new (or only a torn header)
  uint64_t records = 0;          ///< valid records found
  uint64_t torn_bytes = 0;       ///< bytes of an unfinished last record, cut off
  uint64_t corrupt_bytes = 0;    ///< bytes skipped between valid records
  uint64_t corrupt_regions = 0;  ///< number of such regions
};

/// Where services keep journals by default: the first entry of $STATE_DIRECTORY (systemd's
/// StateDirectory=), else /var/lib/meshsense.
std::string DefaultDataDir();

class Journal {
 public:
  /// Record callback during recovery: (file offset of the record, payload, payload size).
  using RecordFn = std::function<void(uint64_t offset, const char* payload, size_t size)>;

  /// Opens (creating it and its directory if needed), locks (one writer per file) and recovers
  /// the journal, calling `on_record` for every valid record in file order. Throws
  /// std::runtime_error naming the path on any failure.
  Journal(JournalOptions options, const RecordFn& on_record);
  /// Flushes and syncs.
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Queues one record; returns its file offset (for ReadAt). No allocation once warmed up.
  uint64_t Append(const void* payload, size_t size);
  /// Writes every queued record with one write(2). False on an I/O error (the data stays queued
  /// and the next Flush retries).
  bool Flush();
  /// fdatasync now (blocking). False on an I/O error.
  bool Sync();
  /// Reads the payload of the record at `offset` into `out` (capacity `cap`), verifying its
  /// checksum; returns the payload size, or 0 when there is no valid record there.
  size_t ReadAt(uint64_t offset, void* out, size_t cap) const;

  const JournalRecovery& recovery() const { return recovery_; }
  const std::string& path() const { return options_.path; }
  /// Logical end of the journal [bytes] (written and queued).
  uint64_t end() const { return end_; }
  /// Bytes appended but not yet written.
  size_t queued_bytes() const { return queue_.size(); }
  uint64_t syncs() const { return syncs_.load(); }
  /// Bytes of the file known to be on stable storage (what a power cut leaves).
  uint64_t synced_bytes() const { return synced_.load(); }
  uint64_t io_errors() const { return io_errors_.load(); }

  /// Size of a record on disk with a payload of `size` bytes.
  static constexpr size_t RecordBytes(size_t size) { return kRecordHeader + size; }
  static constexpr size_t kFileHeader = 16;
  static constexpr size_t kRecordHeader = 8;

 private:
  void Recover(const RecordFn& on_record);
  void SyncThread();

  JournalOptions options_;
  int fd_ = -1;
  JournalRecovery recovery_;
  std::vector<char> queue_;   // encoded records not yet written
  uint64_t written_end_ = 0;  // file offset up to which records were written
  uint64_t end_ = 0;          // written_end_ + queue_.size()
  std::atomic<uint64_t> flushed_{0}, synced_{0}, syncs_{0}, io_errors_{0};
  std::thread sync_thread_;
  std::mutex sync_mutex_;
  std::condition_variable sync_cv_;
  bool stop_ = false;
};

}  // namespace meshsense::io
