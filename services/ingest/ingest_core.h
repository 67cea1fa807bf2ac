#pragma once
/// The logic of meshsense-ingest, free of threads and DDS endpoints (the node wires it up):
/// receiver bytes -> lines -> measurements stamped with their arrival time and the interpolated
/// pose -> journal (written before anything is published) -> RssiMeasurement with a per-vehicle
/// seq; BackfillRequest -> MeasurementBatch chunks read back from the journal, paced by a token
/// bucket so that backfill never takes more than its share of the link.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/io/journal.h"
#include "common/receiver/line.h"
#include "common/service/health.h"
#include "common/validate/validate.h"
#include "meshsense/msg/measurement.h"
#include "meshsense/msg/vehicle.h"
#include "services/ingest/pose_buffer.h"

namespace meshsense::ingest {

/// RssiSample.flags bits (idl/types.idl), and the one this service adds for backfill answers.
inline constexpr uint8_t kFlagPoseValid = 0x01;
inline constexpr uint8_t kFlag433 = 0x02;
inline constexpr uint8_t kFlagWifi = 0x04;
/// Tombstone: the source cannot supply this seq (its journal record is unreadable, or its segment
/// was deleted by retention); only `seq` is meaningful. Fusion marks the seq as accounted for and
/// stops asking.
inline constexpr uint8_t kFlagLost = 0x80;

struct IngestOptions {
  uint32_t vehicle_id = 1;
  uint32_t node_id = 1;
  receiver::ParserOptions parser;
  size_t max_line_bytes = 80;
  double pose_window_s = 0.5;  ///< a measurement farther than this from any VehicleState: no pose
  /// Newer than every VehicleState: dead reckoning from the newest up to this old (states arrive
  /// late or stall for a moment on a busy companion computer; 2 s at 18 m/s with the turn rate
  /// held is metres, far below what a pose-less, unusable measurement costs).
  double pose_extrapolate_s = 2.0;
  /// Path, sync interval, segment size and retention (kind and record size are set by the core).
  io::JournalOptions journal;
  double backfill_rate_hz = 1000;  ///< backfill samples per second (token bucket)
  double backfill_burst_s = 0.05;  ///< bucket depth [s of the rate], at least one chunk
  validate::Limits limits;         ///< every VehicleState and BackfillRequest is checked first
};

class IngestCore {
 public:
  /// Opens and recovers the journal (throws std::runtime_error on failure); the next seq follows
  /// the highest one in the journal's retained segments.
  IngestCore(const IngestOptions& options, Health& health);
  ~IngestCore();

  /// Pose history of this vehicle (other vehicles' states are ignored). Every sample is validated
  /// first (common/validate) against the clock's `now_ns` (0: stamps not judged).
  void OnVehicleState(const msg::VehicleState& s, int64_t now_ns = 0);
  /// Frames, parses and journals the bytes of one read that completed at `arrival_ns`; fills
  /// `out` (cleared first) with the measurements to publish, already written to the journal.
  void OnBytes(const char* data, size_t n, int64_t arrival_ns,
               std::vector<msg::RssiMeasurement>* out);
  /// The device went away: a partial line is dropped (and counted).
  void OnDeviceLost();

  /// Starts answering a request for this vehicle (superseding the previous answer), once it
  /// passed validation (a bad one is counted and dropped; the previous answer goes on).
  void OnBackfillRequest(const msg::BackfillRequest& r, int64_t now_ns = 0);
  /// The next chunk of the current answer if the budget allows at steady time `now_ns`.
  bool NextBackfillChunk(int64_t now_ns, int64_t stamp_ns, msg::MeasurementBatch* out);
  bool backfill_active() const { return answer_.active; }

  uint64_t last_seq() const { return last_seq_; }
  /// Oldest seq backfill can still be answered from: the seqs below it are in segments deleted by
  /// retention (answered with tombstones, counted in `backfill_expired`), or were never journalled.
  uint64_t first_seq() const { return base_seq_; }
  const io::Journal& journal() const { return *journal_; }
  /// Flushes and syncs the journal (shutdown).
  void Sync();
  /// The journalled measurement `seq` (false when it is not in the journal).
  bool ReadSample(uint64_t seq, msg::RssiSample* out) const;

 private:
  void OnLine(std::string_view line, int64_t arrival_ns, std::vector<msg::RssiMeasurement>* out);
  // Drops the index entries of segments the journal deleted; updates the journal gauges.
  void AfterFlush();
  void UpdateJournalGauges();
  void Reject(receiver::LineError e, std::string_view line);

  IngestOptions options_;
  Health& health_;
  receiver::LineParser parser_;
  receiver::LineFramer framer_;
  PoseBuffer poses_;
  std::unique_ptr<io::Journal> journal_;
  // Journal offset of each seq from base_seq_ to last_seq_ (index seq - base_seq_); kMissing if
  // none. Only seqs in retained segments: bounded by retention, not by the aircraft's life.
  std::deque<uint64_t> offsets_;
  uint64_t base_seq_ = 1;
  uint64_t last_seq_ = 0;        // = base_seq_ + offsets_.size() - 1
  uint64_t expired_below_ = 1;   // seqs below this were in deleted segments
  uint64_t first_retained_ = 0;  // the journal's first_retained_offset() when last looked
  uint64_t changes_seen_ = 0;    // and its rotations() + deleted_segments()
  int64_t window_ns_;
  int64_t extrapolate_ns_;

  struct Answer {
    bool active = false;
    uint32_t request_id = 0;
    int64_t request_stamp_ns = 0;
    std::vector<msg::SeqRange> ranges;
    size_t range = 0;
    uint64_t next = 0;
    uint32_t chunk = 0;
  } answer_;
  uint32_t last_request_id_ = 0;
  int64_t last_request_stamp_ = 0;
  bool any_request_ = false;
  double tokens_ = 0;
  int64_t tokens_at_ns_ = 0;

  std::atomic<uint64_t>& lines_;
  std::atomic<uint64_t>& vehicle_states_;
  std::atomic<uint64_t>& measurements_;
  std::atomic<uint64_t>& no_pose_;  // created at 0; counted by Health::Reject("no_pose")
  std::atomic<uint64_t>& vehicle_state_repeated_;
  std::atomic<uint64_t>& journal_errors_;
  std::atomic<uint64_t>& backfill_samples_;
  std::atomic<uint64_t>& backfill_chunks_;
  std::atomic<uint64_t>& backfill_lost_;
  std::atomic<uint64_t>& backfill_expired_;
  std::atomic<uint64_t>& journal_segments_;
  std::atomic<uint64_t>& journal_rotations_;
  std::atomic<uint64_t>& journal_deleted_;
  std::atomic<uint64_t>& first_seq_;
};

}  // namespace meshsense::ingest
