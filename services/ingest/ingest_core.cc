#include "services/ingest/ingest_core.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <spdlog/spdlog.h>

#include "common/io/sample_record.h"

namespace meshsense::ingest {

namespace {

constexpr uint64_t kMissing = std::numeric_limits<uint64_t>::max();
constexpr size_t kChunkSamples = 24;  // MeasurementBatch's bound: one chunk fits one MTU

const char* Describe(receiver::LineError e) {
  switch (e) {
    case receiver::LineError::kEmpty:
      return "an empty line";
    case receiver::LineError::kGarbage:
      return "a line with non-printable bytes";
    case receiver::LineError::kFormat:
      return "a line of neither receiver format";
    case receiver::LineError::kNonNumeric:
      return "a line with a non-numeric field";
    case receiver::LineError::kOutOfRange:
      return "a line with an out-of-range field";
    case receiver::LineError::kUnknownMac:
      return "a WiFi line from a MAC with no emitter id";
    case receiver::LineError::kOverlong:
      return "an overlong line";
    case receiver::LineError::kPartial:
      return "a partial line (device went away)";
    default:
      return "a bad line";
  }
}

// Printable, short rendering of a bad line for the log.
std::string Printable(std::string_view line) {
  std::string s;
  for (char c : line.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      s += c;
    } else {
      static const char* hex = "0123456789abcdef";
      s += "\\x";
      s += hex[u >> 4];
      s += hex[u & 15];
    }
  }
  if (line.size() > 40) s += "...";
  return s;
}

msg::RssiSample ToSample(const io::SampleRecord& r) {
  msg::RssiSample s;
  s.seq(r.seq);
  s.stamp_ns(r.stamp_ns);
  s.emitter_id(r.emitter_id);
  s.rssi_dbm(r.rssi_dbm);
  s.pose().x_m(r.x_m);
  s.pose().y_m(r.y_m);
  s.pose().z_m(r.z_m);
  s.pose().psi_rad(r.psi_rad);
  s.flags(r.flags);
  return s;
}

}  // namespace

IngestCore::IngestCore(const IngestOptions& options, Health& health)
    : options_(options),
      health_(health),
      parser_(options.parser),
      framer_(options.max_line_bytes),
      window_ns_(static_cast<int64_t>(options.pose_window_s * 1e9)),
      extrapolate_ns_(static_cast<int64_t>(options.pose_extrapolate_s * 1e9)),
      lines_(health.Counter("rx_lines")),
      vehicle_states_(health.Counter("vehicle_states")),
      measurements_(health.Counter("measurements")),
      no_pose_(health.Counter("no_pose")),
      vehicle_state_repeated_(health.Counter("vehicle_state_repeated")),
      journal_errors_(health.Counter("journal_errors")),
      backfill_samples_(health.Counter("backfill_samples")),
      backfill_chunks_(health.Counter("backfill_chunks")),
      backfill_lost_(health.Counter("backfill_lost")),
      backfill_expired_(health.Counter("backfill_expired")),
      journal_segments_(health.Counter("journal_segments")),
      journal_rotations_(health.Counter("journal_rotations")),
      journal_deleted_(health.Counter("journal_deleted_segments")),
      first_seq_(health.Counter("first_seq")) {
  // Every kind of bad line has its counter from the start, in a fixed order.
  for (size_t k = 1; k < receiver::kLineErrorKinds; ++k)
    health.Counter(receiver::LineErrorName(static_cast<receiver::LineError>(k)));
  io::JournalOptions jo = options.journal;
  jo.kind = io::kIngestJournal;
  jo.max_record_bytes = io::kSampleRecordBytes;
  uint64_t foreign = 0, out_of_order = 0;
  bool any = false;
  journal_ = std::make_unique<io::Journal>(jo, [&](uint64_t offset, const char* p, size_t n) {
    io::SampleRecord r;
    if (!io::DecodeSample(p, n, &r) || r.vehicle_id != options_.vehicle_id || r.seq == 0) {
      ++foreign;
      return;
    }
    if (!any) {
      any = true;
      base_seq_ = r.seq;  // the oldest seq retained
    } else if (r.seq < base_seq_ + offsets_.size()) {
      ++out_of_order;  // a seq the journal already holds: keep the first
      return;
    }
    while (base_seq_ + offsets_.size() < r.seq) offsets_.push_back(kMissing);
    offsets_.push_back(offset);
  });
  last_seq_ = base_seq_ + offsets_.size() - 1;
  // Seqs below the oldest retained one: expired when older segments were deleted, else (nothing
  // ever deleted) simply not in the journal.
  first_retained_ = journal_->first_retained_offset();
  changes_seen_ = journal_->rotations() + journal_->deleted_segments();
  if (io::Journal::SegmentOf(first_retained_) > 0) expired_below_ = base_seq_;
  const auto& rec = journal_->recovery();
  health.Set("journal_records", rec.records);
  health.Set("journal_torn_bytes", rec.torn_bytes);
  health.Set("journal_corrupt_bytes", rec.corrupt_bytes);
  health.Set("last_seq", last_seq_);
  UpdateJournalGauges();
  if (foreign > 0 || out_of_order > 0)
    spdlog::warn("journal {}: {} records of another vehicle or undecodable, {} repeated seqs",
                 journal_->path(), foreign, out_of_order);
  if (rec.torn_bytes > 0 || rec.corrupt_bytes > 0)
    spdlog::warn("journal {}: cut a torn tail of {} bytes, skipped {} corrupt bytes in {} regions",
                 journal_->path(), rec.torn_bytes, rec.corrupt_bytes, rec.corrupt_regions);
  if (rec.orphaned_segments > 0)
    spdlog::warn(
        "journal {}: the file was deleted but {} newer segments were left; renamed them "
        "to *.orphaned and started a new journal",
        journal_->path(), rec.orphaned_segments);
  if (expired_below_ > 1)
    spdlog::info("journal {}: {} segments retained, seqs {}..{} (older ones deleted by retention)",
                 journal_->path(), journal_->segments(), base_seq_, last_seq_);
  tokens_ = static_cast<double>(kChunkSamples);
}

void IngestCore::UpdateJournalGauges() {
  journal_segments_.store(journal_->segments(), std::memory_order_relaxed);
  journal_rotations_.store(journal_->rotations(), std::memory_order_relaxed);
  journal_deleted_.store(journal_->deleted_segments(), std::memory_order_relaxed);
  first_seq_.store(base_seq_, std::memory_order_relaxed);
}

void IngestCore::AfterFlush() {
  const uint64_t changes = journal_->rotations() + journal_->deleted_segments();
  if (changes == changes_seen_) return;
  changes_seen_ = changes;
  const uint64_t first = journal_->first_retained_offset();
  if (first != first_retained_) {
    // Segments were deleted: their seqs leave the index (and are answered as expired).
    first_retained_ = first;
    while (!offsets_.empty() && (offsets_.front() == kMissing || offsets_.front() < first)) {
      offsets_.pop_front();
      ++base_seq_;
    }
    expired_below_ = base_seq_;
  }
  UpdateJournalGauges();
}

IngestCore::~IngestCore() = default;

void IngestCore::Sync() {
  journal_->Flush();
  journal_->Sync();
  AfterFlush();
}

void IngestCore::OnVehicleState(const msg::VehicleState& s, int64_t now_ns) {
  if (const validate::Problem bad = validate::Check(s, options_.limits, now_ns)) {
    health_.Reject(bad.counter, bad.detail + ": dropped");
    return;
  }
  if (s.vehicle_id() != options_.vehicle_id) return;
  PoseState p;
  p.stamp_ns = s.stamp_ns();
  p.pose = {s.x_m(), s.y_m(), s.z_m(), s.psi_rad()};
  p.speed_mps = s.speed_mps();
  p.turn_rate_rps = s.turn_rate_rps();
  switch (poses_.Add(p)) {
    case PoseBuffer::AddResult::kAdded:
      break;
    case PoseBuffer::AddResult::kNotFinite:
      health_.Reject("bad_vehicle_state", "VehicleState with a non-finite value");
      return;
    case PoseBuffer::AddResult::kRepeated:
      // The same state again (a repeated autopilot report): nothing new, not an error.
      vehicle_state_repeated_.fetch_add(1, std::memory_order_relaxed);
      return;
  }
  vehicle_states_.fetch_add(1, std::memory_order_relaxed);
}

void IngestCore::Reject(receiver::LineError e, std::string_view line) {
  health_.Reject(receiver::LineErrorName(e),
                 std::string("dropped ") + Describe(e) + ": '" + Printable(line) + "'");
}

void IngestCore::OnBytes(const char* data, size_t n, int64_t arrival_ns,
                         std::vector<msg::RssiMeasurement>* out) {
  out->clear();
  framer_.Feed(
      data, n, [&](std::string_view line) { OnLine(line, arrival_ns, out); },
      [&](receiver::LineError e) { Reject(e, {}); });
  if (out->empty()) return;
  // Journal before publish: once write(2) returned, a crash of this process loses nothing.
  if (!journal_->Flush()) journal_errors_.fetch_add(1, std::memory_order_relaxed);
  AfterFlush();
  health_.Set("last_seq", last_seq_);
}

void IngestCore::OnDeviceLost() {
  if (framer_.Reset()) Reject(receiver::LineError::kPartial, {});
}

void IngestCore::OnLine(std::string_view line, int64_t arrival_ns,
                        std::vector<msg::RssiMeasurement>* out) {
  receiver::Reading r;
  const receiver::LineError e = parser_.Parse(line, &r);
  if (e != receiver::LineError::kNone) {
    Reject(e, line);
    return;
  }
  lines_.fetch_add(1, std::memory_order_relaxed);
  io::SampleRecord rec;
  rec.seq = ++last_seq_;
  rec.stamp_ns = arrival_ns;
  rec.vehicle_id = options_.vehicle_id;
  rec.emitter_id = r.emitter_id;
  rec.rssi_dbm = r.rssi_dbm;
  rec.flags = r.kind == receiver::LineKind::k433 ? kFlag433 : kFlagWifi;
  Pose pose;
  if (poses_.Lookup(arrival_ns, window_ns_, &pose, extrapolate_ns_)) {
    rec.x_m = pose.x_m;
    rec.y_m = pose.y_m;
    rec.z_m = pose.z_m;
    rec.psi_rad = static_cast<float>(pose.psi_rad);
    rec.flags |= kFlagPoseValid;
  } else {
    // Counted under no_pose (and logged, rate-limited): journalled and published without a pose,
    // so fusion holds it as rejected (no_pose) and the accounting shows it.
    const int64_t newest = poses_.newest_ns();
    health_.Reject(
        "no_pose",
        "measurement seq " + std::to_string(rec.seq) + " without a pose: " +
            (newest == 0 ? std::string("no VehicleState yet")
                         : "newest VehicleState " +
                               std::to_string((arrival_ns - newest) / 1000000) + " ms before it"));
  }
  char buf[io::kSampleRecordBytes];
  io::EncodeSample(rec, buf);
  offsets_.push_back(journal_->Append(buf, sizeof(buf)));
  measurements_.fetch_add(1, std::memory_order_relaxed);
  msg::RssiMeasurement& m = out->emplace_back();
  m.vehicle_id(options_.vehicle_id);
  m.node_id(options_.node_id);
  m.sample(ToSample(rec));
}

bool IngestCore::ReadSample(uint64_t seq, msg::RssiSample* out) const {
  if (seq < base_seq_ || seq > last_seq_) return false;
  const uint64_t offset = offsets_[seq - base_seq_];
  if (offset == kMissing) return false;
  char buf[io::kSampleRecordBytes];
  if (journal_->ReadAt(offset, buf, sizeof(buf)) != sizeof(buf)) return false;
  io::SampleRecord r;
  if (!io::DecodeSample(buf, sizeof(buf), &r) || r.seq != seq) return false;
  *out = ToSample(r);
  return true;
}

void IngestCore::OnBackfillRequest(const msg::BackfillRequest& r, int64_t now_ns) {
  if (const validate::Problem bad = validate::Check(r, options_.limits, now_ns)) {
    health_.Reject(bad.counter, bad.detail + ": dropped");
    return;
  }
  if (r.vehicle_id() != options_.vehicle_id) return;
  // The same request delivered again (a writer re-matching): nothing new to answer.
  if (any_request_ && r.request_id() == last_request_id_ && r.stamp_ns() == last_request_stamp_)
    return;
  any_request_ = true;
  last_request_id_ = r.request_id();
  last_request_stamp_ = r.stamp_ns();
  health_.Counter("backfill_requests").fetch_add(1, std::memory_order_relaxed);
  answer_ = Answer{};
  answer_.active = true;
  answer_.request_id = r.request_id();
  answer_.request_stamp_ns = r.stamp_ns();
  for (const auto& range : r.missing()) {
    msg::SeqRange c;
    c.first(std::max<uint64_t>(range.first(), 1));
    c.last(std::min<uint64_t>(range.last(), last_seq_));
    if (range.first() > range.last()) {
      health_.Reject("backfill_bad_range", "BackfillRequest with a range whose first > last");
      continue;
    }
    if (c.first() <= c.last()) answer_.ranges.push_back(c);
  }
  if (r.include_newer() && r.highest_seen() < last_seq_) {
    msg::SeqRange c;
    c.first(r.highest_seen() + 1);
    c.last(last_seq_);
    answer_.ranges.push_back(c);
  }
  std::sort(answer_.ranges.begin(), answer_.ranges.end(),
            [](const msg::SeqRange& a, const msg::SeqRange& b) { return a.first() < b.first(); });
  uint64_t asked = 0;
  for (const auto& range : answer_.ranges) asked += range.last() - range.first() + 1;
  spdlog::debug("ingest: backfill request {} from node {}: {} ranges, {} seqs{}", r.request_id(),
                r.node_id(), answer_.ranges.size(), asked,
                r.include_newer() ? " (and everything newer)" : "");
  // What the journal still holds first; seqs below the oldest retained one (tombstones only)
  // after it, so that they do not hold up real data on the link.
  if (!answer_.ranges.empty() && answer_.ranges[0].first() < base_seq_) {
    std::vector<msg::SeqRange> held, older;
    for (const auto& range : answer_.ranges) {
      if (range.last() < base_seq_) {
        older.push_back(range);
      } else if (range.first() >= base_seq_) {
        held.push_back(range);
      } else {
        msg::SeqRange a = range, b = range;
        a.last(base_seq_ - 1);
        b.first(base_seq_);
        older.push_back(a);
        held.push_back(b);
      }
    }
    held.insert(held.end(), older.begin(), older.end());
    answer_.ranges = std::move(held);
  }
  answer_.next = answer_.ranges.empty() ? 0 : answer_.ranges[0].first();
}

bool IngestCore::NextBackfillChunk(int64_t now_ns, int64_t stamp_ns, msg::MeasurementBatch* out) {
  if (!answer_.active) return false;
  // Token bucket in samples.
  const double burst =
      std::max<double>(kChunkSamples, options_.backfill_rate_hz * options_.backfill_burst_s);
  if (tokens_at_ns_ != 0)
    tokens_ = std::min(burst, tokens_ + options_.backfill_rate_hz *
                                            static_cast<double>(now_ns - tokens_at_ns_) * 1e-9);
  tokens_at_ns_ = now_ns;
  // Samples left in the answer, up to one chunk.
  uint64_t left = 0;
  for (size_t i = answer_.range; i < answer_.ranges.size() && left < kChunkSamples; ++i)
    left += answer_.ranges[i].last() -
            (i == answer_.range ? answer_.next : answer_.ranges[i].first()) + 1;
  const double want = static_cast<double>(std::min<uint64_t>(left, kChunkSamples));
  if (tokens_ < std::max(1.0, want)) return false;

  out->vehicle_id(options_.vehicle_id);
  out->node_id(options_.node_id);
  out->stamp_ns(stamp_ns);
  out->request_id(answer_.request_id);
  out->chunk(answer_.chunk++);
  out->samples().clear();
  while (out->samples().size() < kChunkSamples && answer_.range < answer_.ranges.size()) {
    const uint64_t seq = answer_.next;
    msg::RssiSample s;
    if (!ReadSample(seq, &s)) {
      s = msg::RssiSample{};
      s.seq(seq);
      s.flags(kFlagLost);
      // Deleted by retention, or unreadable (corrupt) in a retained segment.
      (seq < expired_below_ ? backfill_expired_ : backfill_lost_)
          .fetch_add(1, std::memory_order_relaxed);
    }
    out->samples().push_back(s);
    if (seq >= answer_.ranges[answer_.range].last()) {
      if (++answer_.range < answer_.ranges.size())
        answer_.next = answer_.ranges[answer_.range].first();
    } else {
      answer_.next = seq + 1;
    }
  }
  const bool last = answer_.range >= answer_.ranges.size();
  out->last(last);
  if (last) answer_.active = false;
  tokens_ -= std::max<double>(1.0, static_cast<double>(out->samples().size()));
  backfill_samples_.fetch_add(out->samples().size(), std::memory_order_relaxed);
  backfill_chunks_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

}  // namespace meshsense::ingest
