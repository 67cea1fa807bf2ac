#pragma once
/// An append-only journal of small records, kept as a sequence of segment files: a checksum per
/// record, writes batched into one write(2) per Flush(), fdatasync batched on a background thread,
/// recovery at open that cuts a torn tail (a record the process did not finish writing) and skips
/// a corrupt region in the middle (bit rot) without losing the valid records after it, rotation to
/// a new segment at a size and retention of the newest segments. Format, segment naming, logical
/// offsets and retention: docs/datapath.md ("Journal format").
///
/// Durability ladder: Append() queues in memory; after Flush() the record is in the kernel and
/// survives a crash of this process (SIGKILL); after the next background sync (at most
/// `sync_interval_s` later) it survives a power cut too. A rotation syncs the old segment before
/// the first record goes to the new one.
///
/// Threads: Append, Flush, ReadAt and the accessors belong to one thread (or are serialised by
/// the caller); Sync may also run on another thread (the background sync does).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace meshsense::io {

struct JournalOptions {
  /// Segment 0 is the file at `path` (also the lock); segment i >= 1 is `path.%06u` (i).
  std::string path;
  /// Application tag in the file header (a journal of another kind is refused at open).
  uint32_t kind = 0;
  /// Background fdatasync period [s] while there is unsynced data; 0: sync in every Flush().
  double sync_interval_s = 0.2;
  /// Largest payload accepted [bytes].
  size_t max_record_bytes = 1024;
  /// A record that would make the current segment larger than this goes to a new segment
  /// (a segment holds at least one record whatever this says). At least one header and one
  /// largest record, below 2^40.
  uint64_t segment_bytes = 64ull << 20;
  /// Segments kept (the current one included): after a rotation, and at open, the oldest beyond
  /// this are deleted. 0 keeps all; otherwise at least 2, so that a complete, synced segment is
  /// always kept besides the one being written (a power cut right after a rotation then still
  /// leaves the newest records that were synced).
  int retain_segments = 0;
};

/// What recovery found at open (over every retained segment).
struct JournalRecovery {
  bool created = false;          ///< the journal was new (or only a torn header)
  uint64_t records = 0;          ///< valid records found
  uint64_t torn_bytes = 0;       ///< bytes of an unfinished last record, cut off
  uint64_t corrupt_bytes = 0;    ///< bytes skipped between valid records
  uint64_t corrupt_regions = 0;  ///< number of such regions
  uint64_t segments = 0;         ///< segments replayed
  /// Segments left behind by a journal whose file at `path` was deleted: renamed to
  /// `<segment>.orphaned`, not replayed (the journal starts afresh).
  uint64_t orphaned_segments = 0;
};

/// Where services keep journals by default: the first entry of $STATE_DIRECTORY (systemd's
/// StateDirectory=), else /var/lib/meshsense.
std::string DefaultDataDir();

class Journal {
 public:
  /// Record callback during recovery: (logical offset of the record, payload, payload size).
  using RecordFn = std::function<void(uint64_t offset, const char* payload, size_t size)>;

  /// Opens (creating it and its directory if needed), locks (one writer per journal: flock on
  /// the file at `path`), applies retention and recovers the journal, calling `on_record` for
  /// every valid record of the retained segments in order. Throws std::runtime_error naming the
  /// path on any failure.
  Journal(JournalOptions options, const RecordFn& on_record);
  /// Flushes and syncs.
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Queues one record; returns its logical offset (for ReadAt), stable across rotations and
  /// restarts. No I/O, and no allocation once warmed up.
  uint64_t Append(const void* payload, size_t size);
  /// Writes every queued record (one write(2) per segment touched), rotating to new segments as
  /// Append decided and deleting the oldest beyond `retain_segments`. False on an I/O error (what
  /// was not written stays queued and the next Flush retries).
  bool Flush();
  /// fdatasync now (blocking). False on an I/O error.
  bool Sync();
  /// Reads the payload of the record at logical `offset` into `out` (capacity `cap`), verifying
  /// its checksum; returns the payload size, or 0 when there is no valid record there (also when
  /// its segment was deleted by retention).
  size_t ReadAt(uint64_t offset, void* out, size_t cap) const;

  const JournalRecovery& recovery() const { return recovery_; }
  const std::string& path() const { return options_.path; }
  /// File name of segment `index` of the journal at `path`.
  static std::string SegmentPath(const std::string& path, uint32_t index);
  /// Deletes every segment of the journal at `path` (not open by anyone): a fresh start.
  static void Remove(const std::string& path);

  /// Logical offsets: segment index in the high bits, byte offset in the segment in the low 40.
  static constexpr int kSegmentShift = 40;
  static constexpr uint64_t kInSegmentMask = (uint64_t{1} << kSegmentShift) - 1;
  static constexpr uint32_t kMaxSegment = (1u << 24) - 1;
  static constexpr uint64_t Logical(uint32_t segment, uint64_t in_segment) {
    return (uint64_t{segment} << kSegmentShift) | in_segment;
  }
  static constexpr uint32_t SegmentOf(uint64_t offset) {
    return static_cast<uint32_t>(offset >> kSegmentShift);
  }
  static constexpr uint64_t InSegment(uint64_t offset) { return offset & kInSegmentMask; }

  /// Logical end of the journal (written and queued): the offset the next Append would return
  /// if it does not rotate.
  uint64_t end() const { return end_; }
  /// Bytes appended but not yet written.
  size_t queued_bytes() const { return queue_.size(); }
  uint64_t syncs() const { return syncs_.load(); }
  /// Logical offset up to which the journal is on stable storage (what a power cut leaves): every
  /// older segment entirely, and the bytes of segment SegmentOf() up to InSegment(). For
  /// segment 0 that is the byte size of the file at `path`.
  uint64_t synced_bytes() const { return synced_.load(); }
  uint64_t io_errors() const { return io_errors_.load(); }

  /// Segments on disk that hold the journal (the current one included).
  size_t segments() const { return retained_.size(); }
  /// Index of the segment being written.
  uint32_t current_segment() const { return cur_seg_; }
  /// Rotations and deleted segments (at open and since) in this process.
  uint64_t rotations() const { return rotations_; }
  uint64_t deleted_segments() const { return deleted_; }
  /// Logical offset of the first byte of the oldest retained segment: any offset below it was
  /// deleted (ReadAt returns 0).
  uint64_t first_retained_offset() const { return Logical(retained_.front(), kFileHeader); }

  /// Size of a record on disk with a payload of `size` bytes.
  static constexpr size_t RecordBytes(size_t size) { return kRecordHeader + size; }
  static constexpr size_t kFileHeader = 16;
  static constexpr size_t kRecordHeader = 8;

 private:
  void Recover(const RecordFn& on_record);
  void RecoverSegment(int fd, uint32_t index, bool last, const RecordFn& on_record);
  bool WriteHeader(int fd) const;
  bool Rotate(uint32_t segment);
  void ApplyRetention();
  bool DeleteSegment(uint32_t segment);
  int ReadFd(uint32_t segment) const;
  bool SyncDir() const;
  void CloseAll();
  void SyncThread();

  JournalOptions options_;
  std::string dir_;   // directory of the segments ("." when `path` has none)
  int lock_fd_ = -1;  // the file at `path` (segment 0), locked for the journal's lifetime
  int fd_ = -1;       // the segment being written (== lock_fd_ while that is segment 0)
  uint32_t cur_seg_ = 0;
  std::deque<uint32_t> retained_;  // segments on disk, oldest first (cur_seg_ last)
  JournalRecovery recovery_;

  // Queue: encoded records not yet written. The first piece continues cur_seg_ at written_end_;
  // each split starts a new segment (at its header's end) at that queue position.
  struct Split {
    size_t at;
    uint32_t segment;
  };
  std::vector<char> queue_;
  std::vector<Split> splits_;
  uint64_t written_end_ = 0;  // offset in cur_seg_ up to which records were written
  uint32_t tail_seg_ = 0;     // the segment the next Append goes to, and its end there
  uint64_t tail_end_ = 0;
  uint64_t end_ = 0;  // Logical(tail_seg_, tail_end_)

  // Reading older segments: one open descriptor, the last one asked for.
  mutable int read_fd_ = -1;
  mutable uint32_t read_seg_ = 0;

  uint64_t rotations_ = 0, deleted_ = 0;
  std::mutex io_mutex_;  // fd_ and flushed_ against the sync thread
  std::atomic<uint64_t> flushed_{0}, synced_{0}, syncs_{0}, io_errors_{0};
  std::thread sync_thread_;
  std::mutex sync_mutex_;
  std::condition_variable sync_cv_;
  bool stop_ = false;
};

}  // namespace meshsense::io
