#include "services/fusion/fusion_core.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <spdlog/spdlog.h>

namespace meshsense::fusion {

namespace {

// RssiSample.flags (idl/types.idl; bit 7 is the ingest's tombstone, docs/datapath.md).
constexpr uint8_t kFlagPoseValid = 0x01;
constexpr uint8_t kFlagLost = 0x80;

io::SampleRecord ToRecord(uint32_t vehicle, const msg::RssiSample& s, io::SampleStatus status) {
  io::SampleRecord r;
  r.seq = s.seq();
  r.stamp_ns = s.stamp_ns();
  r.vehicle_id = vehicle;
  r.emitter_id = s.emitter_id();
  r.rssi_dbm = s.rssi_dbm();
  r.psi_rad = s.pose().psi_rad();
  r.x_m = s.pose().x_m();
  r.y_m = s.pose().y_m();
  r.z_m = s.pose().z_m();
  r.flags = s.flags();
  r.status = status;
  return r;
}

estimation::RssiMeasurement ToMeasurement(const io::SampleRecord& r) {
  estimation::RssiMeasurement m;
  m.vehicle = r.vehicle_id;
  m.seq = r.seq;
  m.stamp_ns = r.stamp_ns;
  m.rssi_dbm = r.rssi_dbm;
  m.sensor = estimation::Vec3(r.x_m, r.y_m, r.z_m);
  return m;
}

}  // namespace

FusionCore::FusionCore(const FusionOptions& options, Health& health)
    : options_(options),
      health_(health),
      live_(health.Counter("live")),
      backfilled_(health.Counter("backfilled")),
      duplicates_(health.Counter("duplicates")),
      fused_live_(health.Counter("fused_live")),
      fused_late_(health.Counter("fused_late")),
      no_pose_(health.Counter("no_pose")),
      lost_at_source_(health.Counter("lost_at_source")),
      ukf_failures_(health.Counter("ukf_failures")) {
  known_vehicles_.insert(options_.vehicles.begin(), options_.vehicles.end());
  limits_.vehicles = options_.vehicles;
  limits_.max_vehicle_id = options_.max_vehicle_id;
  limits_.max_future_s = options_.max_future_s;
  limits_.max_abs_xy_m = options_.max_abs_xy_m;
  limits_.min_z_m = options_.min_z_m;
  limits_.max_z_m = options_.max_z_m;
  limits_.min_rssi_dbm = options_.min_rssi_dbm;
  limits_.max_rssi_dbm = options_.max_rssi_dbm;
  known_emitters_.insert(options_.emitters.begin(), options_.emitters.end());
  for (const char* c :
       {"unknown_emitter", "bad_seq", "bad_rssi", "bad_stamp", "bad_pose", "too_many_emitters"})
    health.Counter(c);
  io::JournalOptions jo = options_.journal;
  jo.kind = io::kFusionJournal;
  jo.max_record_bytes = io::kSampleRecordBytes;
  uint64_t bad = 0, repeated = 0;
  journal_ = std::make_unique<io::Journal>(jo, [&](uint64_t, const char* p, size_t n) {
    io::SampleRecord r;
    if (!io::DecodeSample(p, n, &r) || r.seq == 0 || r.status > io::SampleStatus::kLost) {
      ++bad;
      return;
    }
    Vehicle& v = vehicles_[r.vehicle_id];
    if (!v.held.Insert(r.seq)) {
      ++repeated;
      return;
    }
    ++held_;
    ++replayed_;
    Apply(r, 0);
  });
  const auto& rec = journal_->recovery();
  health.Set("journal_records", rec.records);
  health.Set("journal_torn_bytes", rec.torn_bytes);
  health.Set("replayed", replayed_);
  if (bad > 0 || repeated > 0)
    spdlog::warn("journal {}: {} undecodable records, {} repeated (vehicle, seq) skipped",
                 journal_->path(), bad, repeated);
  if (rec.torn_bytes > 0 || rec.corrupt_bytes > 0)
    spdlog::warn("journal {}: cut a torn tail of {} bytes, skipped {} corrupt bytes",
                 journal_->path(), rec.torn_bytes, rec.corrupt_bytes);
}

FusionCore::~FusionCore() = default;

bool FusionCore::KnownVehicle(uint32_t id) const {
  if (!known_vehicles_.empty()) return known_vehicles_.count(id) > 0;
  return id >= 1 && id <= options_.max_vehicle_id;
}

bool FusionCore::KnownEmitter(uint32_t id) const {
  if (!known_emitters_.empty()) return known_emitters_.count(id) > 0;
  return id <= options_.max_emitter_id;
}

io::SampleStatus FusionCore::Classify(uint32_t, const msg::RssiSample& s, Source source,
                                      int64_t now_ns, const char** reject) {
  using io::SampleStatus;
  if (s.flags() & kFlagLost) return SampleStatus::kLost;
  if (!KnownEmitter(s.emitter_id())) {
    *reject = "unknown_emitter";
    return SampleStatus::kRejected;
  }
  if (const char* bad = validate::CheckSample(s, limits_, now_ns)) {
    *reject = bad;
    return SampleStatus::kRejected;
  }
  if (!(s.flags() & kFlagPoseValid)) return SampleStatus::kNoPose;
  auto it = emitters_.find(s.emitter_id());
  if (it == emitters_.end() && emitters_.size() >= options_.max_emitters) {
    *reject = "too_many_emitters";
    return SampleStatus::kRejected;
  }
  if (source == Source::kBackfill) return SampleStatus::kFusedLate;
  if (it != emitters_.end() && it->second.ukf &&
      s.stamp_ns() <
          it->second.newest_fused_ns - static_cast<int64_t>(options_.live_reorder_s * 1e9))
    return SampleStatus::kFusedLate;
  return SampleStatus::kFusedLive;
}

template <class T>
bool FusionCore::Admit(const T& m, int64_t now_ns) {
  const validate::Problem p = validate::Check(m, limits_, now_ns);
  if (p) health_.Reject(p.counter, p.detail + ": dropped");
  return !p;
}

void FusionCore::OnMeasurement(const msg::RssiMeasurement& m, int64_t now_ns, int64_t steady_ns) {
  if (Admit(m, now_ns)) Add(m.vehicle_id(), m.sample(), Source::kLive, now_ns, steady_ns);
}

void FusionCore::OnBatch(const msg::MeasurementBatch& b, int64_t now_ns, int64_t steady_ns) {
  if (!Admit(b, now_ns)) return;
  for (const auto& sample : b.samples())
    Add(b.vehicle_id(), sample, Source::kBackfill, now_ns, steady_ns);
  OnBatchChunk(b.vehicle_id(), b.request_id(), b.last(), steady_ns);
}

void FusionCore::OnHeartbeat(const msg::Heartbeat& h, int64_t now_ns, int64_t steady_ns) {
  // An aircraft's node id is its vehicle id (docs/architecture.md): its heartbeat says the link is
  // up.
  if (Admit(h, now_ns) && h.node_id() != options_.node_id) OnVehicleHeard(h.node_id(), steady_ns);
}

void FusionCore::Add(uint32_t vehicle, const msg::RssiSample& s, Source source, int64_t now_ns,
                     int64_t steady_ns) {
  if (!KnownVehicle(vehicle)) {  // OnMeasurement / OnBatch checked; this guards direct callers
    health_.Reject("rejected_measurement_vehicle",
                   "dropped a measurement of unknown vehicle " + std::to_string(vehicle));
    return;
  }
  Vehicle& v = vehicles_[vehicle];
  (source == Source::kLive ? live_ : backfilled_).fetch_add(1, std::memory_order_relaxed);
  if (source == Source::kLive) v.last_live_steady_ns = steady_ns;
  const uint64_t seq = s.seq();
  if (seq == 0 || seq > v.held.highest() + options_.max_seq_jump) {
    health_.Reject("bad_seq", "dropped a measurement of vehicle " + std::to_string(vehicle) +
                                  " with seq " + std::to_string(seq));
    return;
  }
  if (v.held.Contains(seq)) {
    duplicates_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const char* reject = nullptr;
  const io::SampleStatus status = Classify(vehicle, s, source, now_ns, &reject);
  if (reject)
    health_.Reject(reject, std::string("held but not fused: vehicle ") + std::to_string(vehicle) +
                               " seq " + std::to_string(seq) + " (" + reject + ")");
  const io::SampleRecord r = ToRecord(vehicle, s, status);
  char buf[io::kSampleRecordBytes];
  io::EncodeSample(r, buf);
  journal_->Append(buf, sizeof(buf));  // journal first: a replay fuses exactly this
  v.held.Insert(seq);
  ++held_;
  Apply(r, steady_ns);
}

estimation::Mat4 FusionCore::PriorCov(uint32_t emitter) const {
  estimation::Mat4 p = options_.tuning.p0;
  const auto area = options_.search.find(emitter);
  if (area != options_.search.end()) {
    p.topLeftCorner<2, 2>().setZero();
    p(0, 0) = p(1, 1) = area->second.sigma_m * area->second.sigma_m;
    p.topRightCorner<2, 2>().setZero();
    p.bottomLeftCorner<2, 2>().setZero();
  }
  return p;
}

FusionCore::Emitter* FusionCore::FindOrCreateEmitter(uint32_t id) {
  auto [it, created] = emitters_.try_emplace(id);
  if (created) it->second.id = id;
  return &it->second;
}

void FusionCore::Apply(const io::SampleRecord& r, int64_t steady_ns) {
  using io::SampleStatus;
  Vehicle& veh = vehicles_[r.vehicle_id];
  switch (r.status) {
    case SampleStatus::kNoPose:
      no_pose_.fetch_add(1, std::memory_order_relaxed);
      ++veh.no_pose;
      return;
    case SampleStatus::kLost:
      lost_at_source_.fetch_add(1, std::memory_order_relaxed);
      ++veh.lost_at_source;
      return;
    case SampleStatus::kRejected:
      ++veh.invalid;
      return;
    case SampleStatus::kFusedLive:
    case SampleStatus::kFusedLate:
      break;
  }
  ++(r.status == SampleStatus::kFusedLate ? veh.late : veh.live);
  Emitter& e = *FindOrCreateEmitter(r.emitter_id);
  const estimation::RssiMeasurement m = ToMeasurement(r);
  const std::tuple<int64_t, uint32_t, uint64_t> key{r.stamp_ns, r.vehicle_id, r.seq};
  const auto area = options_.search.find(r.emitter_id);
  if (area != options_.search.end()) {
    // Where the team was told to look (docs/estimation.md "Search areas").
    e.prior_mean = estimation::Vec4(area->second.mean.x(), area->second.mean.y(),
                                    options_.prior_kappa_dbm, options_.prior_alpha);
  } else if (e.total == 0 || key < e.prior_key) {
    // Truth is unknown: start at the measuring aircraft's position (docs/estimation.md, thesis
    // ch. 5.1.1: "from the sensing aircraft within the detection range"), the earliest one's.
    e.prior_mean = estimation::Vec4(r.x_m, r.y_m, options_.prior_kappa_dbm, options_.prior_alpha);
    e.prior_key = key;
  }
  ++e.total;
  e.newest_ns = std::max(e.newest_ns, r.stamp_ns);
  e.pending.push_back(m);
  if (r.status == SampleStatus::kFusedLate) {
    ++e.late;
    e.late_pending = true;
    e.last_late_steady_ns = steady_ns;
    fused_late_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (!e.ukf) {
    if (options_.live_filter == FusionOptions::LiveFilter::kGaussianSum) {
      auto gs = std::make_unique<estimation::RssiGaussianSumUkf>(options_.tuning, options_.ukf,
                                                                 options_.gaussian_sum);
      gs->InitializeDisc(m.sensor, e.prior_mean.tail<2>(),
                         options_.tuning.p0.bottomRightCorner<2, 2>(),
                         area != options_.search.end() ? &area->second : nullptr);
      e.ukf = std::move(gs);
    } else {
      e.ukf = std::make_unique<estimation::RssiUkf>(options_.tuning, options_.ukf);
      e.ukf->Reset(e.prior_mean, PriorCov(r.emitter_id));
    }
    e.newest_fused_ns = r.stamp_ns;
  }
  const double dt = std::max<int64_t>(0, r.stamp_ns - e.newest_fused_ns) * 1e-9;
  if (dt > 0) e.ukf->Predict(dt);
  if (e.ukf->Update(m) != estimation::Status::kOk)
    ukf_failures_.fetch_add(1, std::memory_order_relaxed);
  e.newest_fused_ns = std::max(e.newest_fused_ns, r.stamp_ns);
  ++e.fused_live;
  fused_live_.fetch_add(1, std::memory_order_relaxed);
  e.dirty = true;
}

void FusionCore::OnBatchChunk(uint32_t vehicle, uint32_t request_id, bool last, int64_t steady_ns) {
  auto it = vehicles_.find(vehicle);
  if (it == vehicles_.end()) return;
  Vehicle& v = it->second;
  if (!v.request_open || request_id != v.request_id) return;
  v.request_progress_steady_ns = steady_ns;
  if (last) v.request_open = false;  // what is still missing is asked for again at once
}

void FusionCore::OnVehicleHeard(uint32_t vehicle, int64_t steady_ns) {
  if (!KnownVehicle(vehicle)) return;
  vehicles_[vehicle].last_heard_steady_ns = steady_ns;
}

void FusionCore::Flush() {
  if (!journal_->Flush()) health_.Counter("journal_errors").fetch_add(1);
}

void FusionCore::DueEstimates(int64_t steady_ns, int64_t min_interval_ns,
                              std::vector<msg::TargetEstimate>* out, int64_t refresh_ns) {
  for (auto& [id, e] : emitters_) {
    if (!e.ukf || !e.ukf->initialized()) continue;
    const bool refresh = refresh_ns > 0 && e.last_publish_steady_ns != 0 &&
                         steady_ns - e.last_publish_steady_ns >= refresh_ns;
    if (!e.dirty && !refresh) continue;
    if (e.last_publish_steady_ns != 0 && steady_ns - e.last_publish_steady_ns < min_interval_ns)
      continue;
    e.dirty = false;
    e.last_publish_steady_ns = steady_ns;
    msg::TargetEstimate& t = out->emplace_back();
    t.emitter_id(id);
    t.estimator(msg::ESTIMATOR_UKF);
    t.stamp_ns(e.newest_fused_ns);
    t.node_id(options_.node_id);
    const estimation::Vec4 mean = e.ukf->mean();
    const estimation::Mat4 cov = e.ukf->covariance();
    for (int i = 0; i < 4; ++i) t.mean()[i] = mean[i];
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) t.covariance()[4 * i + j] = cov(i, j);
    t.measurements(e.fused_live);
    t.late(0);
  }
}

void FusionCore::DueRequests(int64_t now_ns, int64_t steady_ns,
                             std::vector<msg::BackfillRequest>* out) {
  for (auto& [vid, v] : vehicles_) {
    const int64_t alive_ns = static_cast<int64_t>(options_.link_alive_s * 1e9);
    const int64_t retry_ns = static_cast<int64_t>(options_.backfill_retry_s * 1e9);
    const bool live = v.last_live_steady_ns != 0 && steady_ns - v.last_live_steady_ns <= alive_ns;
    const bool heard =
        v.last_heard_steady_ns != 0 && steady_ns - v.last_heard_steady_ns <= alive_ns;
    // Heard but quiet: its newest measurements may all have been lost (nothing after them shows
    // the gap), so ask for everything after the highest held too, once per retry period.
    const bool tail = heard && !live &&
                      (v.last_tail_request_steady_ns == 0 ||
                       steady_ns - v.last_tail_request_steady_ns >= retry_ns);
    if (v.held.missing_count() == 0 && !tail) {
      v.gap_since_steady_ns = 0;
      v.request_open = false;
      continue;
    }
    if (!live && !heard) continue;  // the link is not back yet: asking now only adds lost traffic
    if (v.held.missing_count() > 0) {
      if (v.gap_since_steady_ns == 0) v.gap_since_steady_ns = steady_ns;
      if (steady_ns - v.gap_since_steady_ns < static_cast<int64_t>(options_.gap_grace_s * 1e9))
        continue;
    }
    if (!tail && v.request_open && steady_ns - v.request_progress_steady_ns < retry_ns) continue;
    if (tail) v.last_tail_request_steady_ns = steady_ns;
    msg::BackfillRequest& r = out->emplace_back();
    r.vehicle_id(vid);
    r.stamp_ns(now_ns);
    r.node_id(options_.node_id);
    r.request_id(next_request_id_++);
    r.highest_seen(v.held.highest());
    r.include_newer(tail);
    // At most what a request may ask for (validate::Limits::max_backfill_span, what ingest
    // accepts): a larger gap (seqs may jump by up to max_seq_jump) is asked for in parts.
    uint64_t span = 0;
    for (const auto& [first, last] : v.held.Missing(32)) {
      if (span >= limits_.max_backfill_span) break;
      msg::SeqRange range;
      range.first(first);
      range.last(std::min<uint64_t>(last, first + (limits_.max_backfill_span - span) - 1));
      span += range.last() - range.first() + 1;
      r.missing().push_back(range);
    }
    v.request_open = true;
    v.request_id = r.request_id();
    v.request_progress_steady_ns = steady_ns;
  }
}

void FusionCore::DueBatchJobs(int64_t steady_ns, bool periodic, int64_t settle_ns,
                              std::vector<BatchJob>* out) {
  for (auto& [id, e] : emitters_) {
    if (e.pending.empty() || e.batch_running) continue;
    const bool settled = e.late_pending && steady_ns - e.last_late_steady_ns >= settle_ns;
    if (!periodic && !settled) continue;
    BatchJob& job = out->emplace_back();
    job.emitter_id = id;
    job.added.swap(e.pending);
    job.prior_mean = e.prior_mean;
    if (options_.search.count(id)) job.prior_cov = PriorCov(id);
    if (e.ukf && e.ukf->initialized()) job.guess = e.ukf->mean();
    job.total = e.total;
    job.late = e.late;
    job.newest_stamp_ns = e.newest_ns;
    e.late_pending = false;
    e.batch_running = true;
  }
}

void FusionCore::BatchDone(uint32_t emitter_id) {
  auto it = emitters_.find(emitter_id);
  if (it != emitters_.end()) it->second.batch_running = false;
}

std::vector<FusionCore::Delivery> FusionCore::Deliveries() const {
  std::vector<Delivery> out;
  for (const auto& [id, v] : vehicles_) {
    const uint64_t missing = v.held.missing_count();
    const uint64_t highest = v.held.highest();
    out.push_back({id, highest, highest >= missing ? highest - missing : 0, v.live, v.late, missing,
                   v.no_pose, v.invalid, v.lost_at_source});
  }
  return out;
}

uint64_t FusionCore::missing() const {
  uint64_t m = 0;
  for (const auto& [vid, v] : vehicles_) m += v.held.missing_count();
  return m;
}

const SeqSet* FusionCore::seqs(uint32_t vehicle) const {
  auto it = vehicles_.find(vehicle);
  return it == vehicles_.end() ? nullptr : &it->second.held;
}

const estimation::RssiEstimator* FusionCore::filter(uint32_t emitter_id) const {
  auto it = emitters_.find(emitter_id);
  return it == emitters_.end() ? nullptr : it->second.ukf.get();
}

}  // namespace meshsense::fusion
