#pragma once
/// The logic of meshsense-fusion, free of threads and DDS endpoints (the node wires it up):
/// measurements from the live stream and from backfill are checked, de-duplicated by
/// (vehicle, seq), journalled, and fused: per emitter a live UKF on what arrives in time, and the
/// set of all measurements for the batch smoother (which runs elsewhere, see BatchWorker). It
/// tracks the seqs held per vehicle and says when to ask for the gaps. After a restart it replays
/// its journal, so it neither asks for everything again nor fuses anything twice.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "common/estimation/estimator.h"
#include "common/estimation/gaussian_sum.h"
#include "common/estimation/ukf.h"
#include "common/io/journal.h"
#include "common/io/sample_record.h"
#include "common/service/health.h"
#include "common/validate/validate.h"
#include "meshsense/msg/estimate.h"
#include "meshsense/msg/measurement.h"
#include "meshsense/msg/mesh.h"
#include "services/fusion/seq_set.h"

namespace meshsense::fusion {

struct FusionOptions {
  uint32_t node_id = 0;
  /// Known ids; an empty list accepts any id up to the max (a stream of garbage ids is bounded
  /// by max_emitters).
  std::vector<uint32_t> emitters;
  std::vector<uint32_t> vehicles;
  uint32_t max_emitter_id = 65535;
  uint32_t max_vehicle_id = 254;
  size_t max_emitters = 256;
  /// Sanity limits.
  double max_future_s = 5.0;    ///< stamps later than now + this are rejected
  double max_abs_xy_m = 100e3;  ///< |x|, |y| of a pose
  double min_z_m = -100, max_z_m = 10e3;
  double min_rssi_dbm = -150, max_rssi_dbm = 30;
  uint64_t max_seq_jump = 10'000'000;  ///< a seq this far above the highest held is garbage
  /// Live filter (docs/models.md eq. 5.1-5.3): initial state [first sensor x, y, kappa, alpha], P0.
  estimation::RssiTuning tuning = estimation::RssiTuning::Thesis();
  estimation::UkfParams ukf = estimation::UkfParams::Default();
  /// The live filter: the Gaussian-sum UKF over the listening disc of the first measuring
  /// aircraft (default; a single UKF started at that aircraft locks onto wrong points, see
  /// docs/estimation.md), or the single UKF of docs/models.md started at that aircraft with P0.
  enum class LiveFilter { kGaussianSum, kSingle };
  LiveFilter live_filter = LiveFilter::kGaussianSum;
  /// 200 m grid spacing (61 components over an 800 m disc) instead of the library's 100 m (241):
  /// the same accuracy in `meshsense-lab filters --runs 50 --seed 1 --gs-spacing 200` (final
  /// 3.09 m, ANEES 2.00, against 3.03 m, 1.94) at a quarter of the cost while the ring ambiguity
  /// lasts, which is what the ground station's throughput needs.
  estimation::GaussianSumOptions gaussian_sum = [] {
    estimation::GaussianSumOptions g;
    g.spacing_m = 200.0;
    return g;
  }();
  double prior_kappa_dbm = 11.5;
  double prior_alpha = 3.5;
  /// Search areas per emitter id (the mission's planner.search, docs/estimation.md "Search
  /// areas"): where the team was told to look. With one, the emitter's prior is centred there
  /// with sigma_m instead of at the first measuring aircraft, and the Gaussian sum's components
  /// are weighted by it, so that the range ring's wrong side starts as unlikely as the area says.
  std::map<uint32_t, estimation::RssiGaussianSumUkf::Area> search;
  /// A live sample this much older than the filter's newest goes to the batch only.
  double live_reorder_s = 2.0;
  /// Backfill policy.
  double link_alive_s = 2.0;      ///< a vehicle is "back" while its live samples arrive this often
  double gap_grace_s = 0.2;       ///< a gap must be this old before it is asked for
  double backfill_retry_s = 3.0;  ///< ask again when an answer makes no progress for this long
  /// Journal (path, sync interval).
  io::JournalOptions journal;
};

enum class Source { kLive, kBackfill };

/// The work for the batch smoother of one emitter: what is new since its last job.
struct BatchJob {
  uint32_t emitter_id = 0;
  std::vector<estimation::RssiMeasurement> added;
  estimation::Vec4 prior_mean = estimation::Vec4::Zero();
  std::optional<estimation::Mat4> prior_cov;  ///< a search area's prior (else the smoother's P0)
  std::optional<estimation::Vec4> guess;      ///< where to start (the live filter's mean)
  uint64_t total = 0;                         ///< measurements of the emitter after this job
  uint64_t late = 0;                          ///< of those, late
  int64_t newest_stamp_ns = 0;
};

class FusionCore {
 public:
  /// Opens the journal (throws std::runtime_error) and replays it.
  FusionCore(const FusionOptions& options, Health& health);
  ~FusionCore();

  /// The topics' samples: validated (common/validate; a bad one is counted as
  /// rejected_<type>_<reason> and dropped), then Add / OnBatchChunk / OnVehicleHeard. `now_ns` is
  /// the clock (0 while a simulated clock is not valid), `steady_ns` steady time.
  void OnMeasurement(const msg::RssiMeasurement& m, int64_t now_ns, int64_t steady_ns);
  void OnBatch(const msg::MeasurementBatch& b, int64_t now_ns, int64_t steady_ns);
  void OnHeartbeat(const msg::Heartbeat& h, int64_t now_ns, int64_t steady_ns);

  /// One measurement of `vehicle` (live or from a backfill answer) at clock time `now_ns` and
  /// steady time `steady_ns`. Journalled (queued) before it is fused.
  void Add(uint32_t vehicle, const msg::RssiSample& s, Source source, int64_t now_ns,
           int64_t steady_ns);
  /// A chunk of a backfill answer for `vehicle` arrived (after its samples were added).
  void OnBatchChunk(uint32_t vehicle, uint32_t request_id, bool last, int64_t steady_ns);
  /// The vehicle's node was heard (its Heartbeat): the link to it is up even when no live
  /// measurement arrives (its receiver is quiet, or every live sample was lost).
  void OnVehicleHeard(uint32_t vehicle, int64_t steady_ns);
  /// Writes what was journalled since the last call (one write(2)). The journal may lag the
  /// in-memory state by what is queued: after a crash that tail is simply asked for again.
  void Flush();
  /// Flush() once at least `bytes` are queued.
  void FlushIfAbove(size_t bytes) {
    if (journal_->queued_bytes() >= bytes) Flush();
  }

  /// UKF estimates of emitters updated since their last publication, at most one per emitter
  /// per `min_interval_ns` (steady time).
  /// Also an unchanged estimate once `refresh_ns` has passed since its last publication (> 0), so
  /// planners and operators see a live ground station while no measurement arrives.
  void DueEstimates(int64_t steady_ns, int64_t min_interval_ns,
                    std::vector<msg::TargetEstimate>* out, int64_t refresh_ns = 0);
  /// Backfill requests due now (one per vehicle with gaps whose link is back).
  void DueRequests(int64_t now_ns, int64_t steady_ns, std::vector<msg::BackfillRequest>* out);
  /// Batch jobs for emitters with new measurements: all of them when `periodic`, else only those
  /// with late data that has settled (no new late data for `settle_ns`).
  void DueBatchJobs(int64_t steady_ns, bool periodic, int64_t settle_ns,
                    std::vector<BatchJob>* out);
  /// The worker finished an emitter's job: its next job may go.
  void BatchDone(uint32_t emitter_id);

  /// Per-vehicle delivery: what is held, how it arrived, what is still missing.
  struct Delivery {
    uint32_t vehicle_id;
    uint64_t highest_seq, held, live, late, missing;
    uint64_t no_pose = 0, invalid = 0, lost_at_source = 0;
  };
  std::vector<Delivery> Deliveries() const;

  /// Totals (also in Health counters).
  uint64_t held() const { return held_; }
  uint64_t missing() const;
  const SeqSet* seqs(uint32_t vehicle) const;
  size_t emitters() const { return emitters_.size(); }
  /// The live filter's state of an emitter (tests).
  const estimation::RssiEstimator* filter(uint32_t emitter_id) const;
  uint64_t replayed() const { return replayed_; }
  const io::Journal& journal() const { return *journal_; }

 private:
  struct Vehicle {
    SeqSet held;
    int64_t last_live_steady_ns = 0;
    int64_t last_heard_steady_ns = 0;  // its Heartbeat
    int64_t last_tail_request_steady_ns = 0;
    int64_t gap_since_steady_ns = 0;  // when missing became non-zero (0: no gap)
    bool request_open = false;
    uint32_t request_id = 0;
    int64_t request_progress_steady_ns = 0;  // last chunk (or the request) of the open request
    uint64_t live = 0;                       // fused by the live filter as it arrived
    uint64_t late = 0;                       // backfilled or out of order
    uint64_t no_pose = 0, invalid = 0, lost_at_source = 0;  // held, not fused: why
  };
  struct Emitter {
    uint32_t id = 0;
    std::unique_ptr<estimation::RssiEstimator> ukf;
    int64_t newest_fused_ns = 0;
    int64_t newest_ns = 0;
    uint64_t fused_live = 0;
    uint64_t total = 0;  // usable measurements (live + late)
    uint64_t late = 0;
    bool dirty = false;
    int64_t last_publish_steady_ns = 0;
    // The batch prior's mean: the position of the earliest measurement held (stamp, then vehicle
    // and seq), a function of the measurements, not of the order they arrived in.
    estimation::Vec4 prior_mean = estimation::Vec4::Zero();
    std::tuple<int64_t, uint32_t, uint64_t> prior_key{0, 0, 0};
    std::vector<estimation::RssiMeasurement> pending;  // for the next batch job
    bool late_pending = false;
    int64_t last_late_steady_ns = 0;
    bool batch_running = false;
  };

  /// Decides the status of a new (not duplicate) sample; names the reject counter if any.
  io::SampleStatus Classify(uint32_t vehicle, const msg::RssiSample& s, Source source,
                            int64_t now_ns, const char** reject);
  /// Applies a held record (live or replayed): UKF and batch bookkeeping.
  void Apply(const io::SampleRecord& r, int64_t steady_ns);
  /// P0, with a search area's position variance for an emitter that has one.
  estimation::Mat4 PriorCov(uint32_t emitter) const;
  Emitter* FindOrCreateEmitter(uint32_t id);
  bool KnownVehicle(uint32_t id) const;
  template <class T>
  bool Admit(const T& m, int64_t now_ns);
  bool KnownEmitter(uint32_t id) const;

  FusionOptions options_;
  validate::Limits limits_;
  Health& health_;
  std::unique_ptr<io::Journal> journal_;
  std::map<uint32_t, Vehicle> vehicles_;
  std::map<uint32_t, Emitter> emitters_;
  std::unordered_set<uint32_t> known_vehicles_, known_emitters_;
  uint64_t held_ = 0;
  uint64_t replayed_ = 0;
  uint32_t next_request_id_ = 1;

  std::atomic<uint64_t>& live_;
  std::atomic<uint64_t>& backfilled_;
  std::atomic<uint64_t>& duplicates_;
  std::atomic<uint64_t>& fused_live_;
  std::atomic<uint64_t>& fused_late_;
  std::atomic<uint64_t>& no_pose_;
  std::atomic<uint64_t>& lost_at_source_;
  std::atomic<uint64_t>& ukf_failures_;
};

}  // namespace meshsense::fusion
