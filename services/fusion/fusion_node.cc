// meshsense-fusion: the ground station's fusion centre. RssiMeasurement (live) and
// MeasurementBatch (backfill) -> journal -> live UKF per emitter and the Ceres batch smoother ->
// TargetEstimate; gaps in each vehicle's seqs -> BackfillRequest (docs/architecture.md, "Nothing
// lost"). The loop thread runs FusionCore; the batch smoother runs on a low-priority worker.

#include "services/fusion/fusion_node.h"

#include <map>

#include <spdlog/spdlog.h>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/service/journal_config.h"
#include "common/service/service.h"
#include "common/util/search_areas.h"
#include "services/fusion/batch_worker.h"
#include "services/fusion/fusion_core.h"

namespace meshsense::fusion {
namespace {

estimation::Mat4 Diagonal(const Config& c, const std::string& key,
                          const std::vector<double>& fallback) {
  const auto d = c.GetList<double>(key, fallback);
  if (d.size() != 4) c.Fail(key, "must list 4 numbers (x, y, kappa, alpha)");
  for (double v : d)
    if (!(v >= 0)) c.Fail(key, "entries must be >= 0");
  estimation::Mat4 m = estimation::Mat4::Zero();
  for (int i = 0; i < 4; ++i) m(i, i) = d[static_cast<size_t>(i)];
  return m;
}

std::vector<uint32_t> Ids(const Config& c, const std::string& key) {
  const auto v = c.GetList<int64_t>(key, {});
  std::vector<uint32_t> out;
  for (int64_t x : v) {
    if (x < 0 || x > 0x7fffffff) c.Fail(key, "ids must be in [0, 2^31)");
    out.push_back(static_cast<uint32_t>(x));
  }
  return out;
}

struct NodeOptions {
  FusionOptions core;
  estimation::BatchOptions batch;
  double estimate_min_interval_s = 0.1;
  double estimate_refresh_s =
      0.5;  ///< republish unchanged estimates (UKF, newest batch) this often (wall s; 0: never)
  double batch_period_s = 5.0;
  double batch_settle_s = 0.5;
  double backfill_period_s = 0.25;
  double journal_flush_s = 0.01;
  size_t max_take = 4096;
};

NodeOptions ReadOptions(Service& s) {
  const Config& c = s.section();
  NodeOptions n;
  FusionOptions& o = n.core;
  o.node_id = s.node_id();
  o.emitters = Ids(c, "emitters");
  o.vehicles = Ids(c, "vehicles");
  if (o.vehicles.empty()) o.vehicles = s.limits().vehicles;  // the mission's top-level list
  o.max_emitter_id = c.GetInRange<uint32_t>("max_emitter_id", 65535, 0, 0x7fffffff);
  o.max_vehicle_id = c.GetInRange<uint32_t>("max_vehicle_id", 254, 1, 1000000);
  o.max_emitters = c.GetInRange<uint32_t>("max_emitters", 256, 1, 100000);
  o.max_future_s = c.GetInRange<double>("max_future_s", 5.0, 0.0, 86400.0);
  o.max_abs_xy_m = c.GetInRange<double>("max_abs_xy_m", 100e3, 1.0, 1e7);
  const auto z = c.GetList<double>("z_range_m", {-100.0, 10e3});
  if (z.size() != 2 || z[0] >= z[1]) c.Fail("z_range_m", "must be [min, max] with min < max");
  o.min_z_m = z[0];
  o.max_z_m = z[1];
  const auto rssi = c.GetList<double>("rssi_range_dbm", {-150.0, 30.0});
  if (rssi.size() != 2 || rssi[0] >= rssi[1])
    c.Fail("rssi_range_dbm", "must be [min, max] with min < max");
  o.min_rssi_dbm = rssi[0];
  o.max_rssi_dbm = rssi[1];
  o.prior_kappa_dbm = c.GetInRange<double>("prior_kappa_dbm", 11.5, -200.0, 200.0);
  o.prior_alpha = c.GetInRange<double>("prior_alpha", 3.5, 0.5, 10.0);
  const auto thesis = estimation::RssiTuning::Thesis();
  o.tuning.q = Diagonal(c, "q_diag", {1e-2, 1e-2, 5e-10, 5e-9});
  o.tuning.step_s = c.GetInRange<double>("q_step_s", 0.2, 1e-3, 60.0);
  o.tuning.p0 = Diagonal(c, "p0_diag", {2e4, 2e4, 1e-7, 2e-4});
  o.tuning.r_db2 = c.GetInRange<double>("r_db2", thesis.r_db2, 1e-6, 1e4);
  for (int i = 0; i < 4; ++i)
    if (!(o.tuning.p0(i, i) > 0)) c.Fail("p0_diag", "entries must be > 0");
  const std::string preset = c.GetChoice("ukf_preset", "default", {"default", "thesis"});
  o.ukf = preset == "thesis" ? estimation::UkfParams::Thesis() : estimation::UkfParams::Default();
  o.live_filter = c.GetChoice("live_filter", "gs-ukf", {"gs-ukf", "ukf"}) == "ukf"
                      ? FusionOptions::LiveFilter::kSingle
                      : FusionOptions::LiveFilter::kGaussianSum;
  o.gaussian_sum.listen_radius_m = c.GetInRange<double>("listen_radius_m", 800.0, 10.0, 100e3);
  o.gaussian_sum.spacing_m = c.GetInRange<double>("gs_spacing_m", 200.0, 1.0, 100e3);
  o.gaussian_sum.max_components = c.GetInRange<int>("gs_max_components", 256, 1, 4096);
  // The mission's search areas (the planner's `search:` list; kappa and alpha there are the
  // planner's, fusion has prior_kappa_dbm and prior_alpha).
  for (const SearchArea& a : ReadSearchAreas(c))
    o.search[a.emitter_id] = {Eigen::Vector2d(a.x_m, a.y_m), a.sigma_m};
  o.live_reorder_s = c.GetInRange<double>("live_reorder_s", 2.0, 0.0, 3600.0);
  o.link_alive_s = c.GetInRange<double>("link_alive_s", 2.0, 0.01, 600.0);
  o.gap_grace_s = c.GetInRange<double>("gap_grace_s", 0.2, 0.0, 600.0);
  o.backfill_retry_s = c.GetInRange<double>("backfill_retry_s", 3.0, 0.05, 3600.0);
  // Fusion's journal is its state (a restart replays it to rebuild the estimates), so by default
  // it keeps every segment of the mission; a new mission starts a new journal. A ground station
  // that must cap its disk sets a retention, and a restart then rebuilds from what is retained.
  o.journal = ReadJournalOptions(c, {"fusion.journal", 0.2, 0});

  n.batch.p0 = o.tuning.p0;
  n.batch.r_db2 = o.tuning.r_db2;
  n.batch.max_iterations = c.GetInRange<int>("batch_max_iterations", 50, 1, 10000);
  n.estimate_min_interval_s = c.GetInRange<double>("estimate_min_interval_s", 0.1, 0.0, 60.0);
  n.estimate_refresh_s = c.GetInRange<double>("estimate_refresh_s", 0.5, 0.0, 3600.0);
  n.batch_period_s = c.GetInRange<double>("batch_period_s", 5.0, 0.05, 3600.0);
  n.batch_settle_s = c.GetInRange<double>("batch_settle_s", 0.5, 0.0, 600.0);
  n.backfill_period_s = c.GetInRange<double>("backfill_period_s", 0.25, 0.01, 60.0);
  n.journal_flush_s = c.GetInRange<double>("journal_flush_interval_s", 0.01, 0.001, 10.0);
  return n;
}

class FusionNode final : public Node {
 public:
  explicit FusionNode(Service& s) : s_(s), options_(ReadOptions(s)) {
    s.config().Finish();  // reject typos before touching the disk
    const int64_t t0 = SteadyNowNs();
    core_ = std::make_unique<FusionCore>(options_.core, s.health());
    if (core_->replayed() > 0)
      spdlog::info("fusion: resumed from {}: {} measurements of {} emitters in {:.3f} s",
                   options_.core.journal.path, core_->replayed(), core_->emitters(),
                   (SteadyNowNs() - t0) * 1e-9);
    // A deep queue (deploy/qos/meshsense.xml).
    rssi_reader_ = std::make_unique<dds::Reader<msg::RssiMeasurement>>(
        s.participant(), dds::EndpointOptions::Profile("RssiMeasurement_fusion"));
    batch_reader_ = std::make_unique<dds::Reader<msg::MeasurementBatch>>(s.participant());
    heartbeat_reader_ = std::make_unique<dds::Reader<msg::Heartbeat>>(s.participant());
    estimate_writer_ = std::make_unique<dds::Writer<msg::TargetEstimate>>(s.participant());
    request_writer_ = std::make_unique<dds::Writer<msg::BackfillRequest>>(s.participant());
    delivery_writer_ = std::make_unique<dds::Writer<msg::DeliveryReport>>(s.participant());
    worker_ = std::make_unique<BatchWorker>(options_.batch, [this] { results_ready_.Notify(); });
    Health& h = s.health();
    estimates_ukf_ = &h.Counter("estimates_ukf");
    estimates_batch_ = &h.Counter("estimates_batch");
    estimates_batch_repeats_ = &h.Counter("estimates_batch_repeats");
    batch_runs_ = &h.Counter("batch_runs");
    batch_failures_ = &h.Counter("batch_failures");
    requests_ = &h.Counter("backfill_requests");
    publish_failed_ = &h.Counter("publish_failed");
    h.Set("held", core_->held());
    h.Set("missing", core_->missing());

    min_interval_ns_ = static_cast<int64_t>(options_.estimate_min_interval_s * 1e9);
    refresh_ns_ = static_cast<int64_t>(options_.estimate_refresh_s * 1e9);
    if (refresh_ns_ > 0) {
      s.loop().Every(wall_, options_.estimate_refresh_s, [this] { PublishEstimates(); });
      s.loop().Every(wall_, options_.estimate_refresh_s, [this] { RepeatBatches(); });
    }
    s.loop().Watch(rssi_reader_->data_condition(), [this] { OnLive(); });
    s.loop().Watch(batch_reader_->data_condition(), [this] { OnBackfill(); });
    s.loop().OnNotify(results_ready_, [this] { OnBatchResults(); });
    s.loop().OnData(*heartbeat_reader_, [this](const msg::Heartbeat& h, const auto& info) {
      if (s_.Entitled(heartbeat_reader_->WriterNode(info), h.node_id(), "Heartbeat"))
        core_->OnHeartbeat(h, s_.clock().NowNs(), SteadyNowNs());
    });
    // Trailing edge of the per-emitter rate limit (with no limit, estimates go out as input is
    // drained and nothing is ever held back).
    if (min_interval_ns_ > 0)
      s.loop().Every(wall_, std::max(0.005, std::min(0.05, options_.estimate_min_interval_s / 2)),
                     [this] { PublishEstimates(); });
    s.loop().Every(wall_, options_.journal_flush_s, [this] { core_->Flush(); });
    s.loop().Every(wall_, options_.backfill_period_s, [this] { Requests(); });
    s.loop().Every(wall_, options_.batch_period_s, [this] { Batch(/*periodic=*/true); });
    s.loop().Every(wall_, 0.1, [this] { Batch(/*periodic=*/false); });
    s.loop().Every(wall_, 1.0, [this] { Gauges(); });
    // Estimates of what was replayed, and its batch solution, right away.
    PublishEstimates();
    Batch(/*periodic=*/true);
  }

  void Shutdown() override {
    core_->Flush();
    Gauges();
  }

 private:
  void OnLive() {
    const int64_t now = s_.clock().NowNs(), steady = SteadyNowNs();
    rssi_reader_->TakeAll(
        [&](const msg::RssiMeasurement& m, const auto& info) {
          if (s_.Entitled(rssi_reader_->WriterNode(info), m.vehicle_id(), "RssiMeasurement"))
            core_->OnMeasurement(m, now, steady);
        },
        options_.max_take);
    core_->FlushIfAbove(kFlushBytes);
    PublishEstimates();
  }

  void OnBackfill() {
    const int64_t now = s_.clock().NowNs(), steady = SteadyNowNs();
    batch_reader_->TakeAll(
        [&](const msg::MeasurementBatch& b, const auto& info) {
          // A foreign batch could fill vehicle n's seqs with junk that its real ones then
          // duplicate: only aircraft n answers for n.
          if (s_.Entitled(batch_reader_->WriterNode(info), b.vehicle_id(), "MeasurementBatch"))
            core_->OnBatch(b, now, steady);
        },
        options_.max_take / 24 + 1);
    core_->FlushIfAbove(kFlushBytes);
    PublishEstimates();
  }

  void PublishEstimates() {
    estimates_.clear();
    core_->DueEstimates(SteadyNowNs(), min_interval_ns_, &estimates_, refresh_ns_);
    for (const auto& e : estimates_) {
      CountWrite(estimate_writer_->Write(e), *estimates_ukf_, *publish_failed_);
    }
  }

  // The newest batch estimate of every emitter again, as the UKF's are refreshed: planners read
  // estimates best effort across the mesh (deploy/qos/meshsense.xml), and one that missed a
  // solve's only copy would plan on the one before until the next solve got through.
  void RepeatBatches() {
    for (const auto& [id, t] : batch_latest_)
      CountWrite(estimate_writer_->Write(t), *estimates_batch_repeats_, *publish_failed_);
  }

  void Requests() {
    requests_out_.clear();
    core_->DueRequests(s_.clock().NowNs(), SteadyNowNs(), &requests_out_);
    for (const auto& r : requests_out_) {
      if (request_writer_->Write(r)) {
        requests_->fetch_add(1, std::memory_order_relaxed);
        spdlog::debug(
            "fusion: backfill request {} to vehicle {}: {} ranges from seq {} ({} ingest readers, "
            "{} batch writers matched)",
            r.request_id(), r.vehicle_id(), r.missing().size(),
            r.missing().empty() ? 0 : r.missing()[0].first(), request_writer_->Matched(),
            batch_reader_->Matched());
      } else {
        publish_failed_->fetch_add(1, std::memory_order_relaxed);
      }
    }
  }

  void Batch(bool periodic) {
    jobs_.clear();
    core_->DueBatchJobs(SteadyNowNs(), periodic,
                        static_cast<int64_t>(options_.batch_settle_s * 1e9), &jobs_);
    worker_->Submit(&jobs_);
  }

  void OnBatchResults() {
    results_.clear();
    worker_->TakeResults(&results_);
    for (const auto& r : results_) {
      core_->BatchDone(r.emitter_id);
      batch_runs_->fetch_add(1, std::memory_order_relaxed);
      solve_us_max_ = std::max<uint64_t>(solve_us_max_, static_cast<uint64_t>(r.solve_s * 1e6));
      residuals_max_ = std::max(residuals_max_, r.residuals);
      const auto st = r.summary.status;
      if (st != estimation::Status::kOk && st != estimation::Status::kNoConvergence &&
          st != estimation::Status::kRankDeficient) {
        s_.health().Reject("batch_failures", "batch smoother of emitter " +
                                                 std::to_string(r.emitter_id) +
                                                 " failed: " + estimation::ToString(st));
        continue;
      }
      msg::TargetEstimate t;
      t.emitter_id(r.emitter_id);
      t.estimator(msg::ESTIMATOR_BATCH);
      t.stamp_ns(r.newest_stamp_ns);
      t.node_id(s_.node_id());
      for (int i = 0; i < 4; ++i) t.mean()[i] = r.summary.mean[i];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) t.covariance()[4 * i + j] = r.summary.covariance(i, j);
      t.measurements(r.measurements);
      t.late(r.late);
      CountWrite(estimate_writer_->Write(t), *estimates_batch_, *publish_failed_);
      batch_latest_[r.emitter_id] = t;
      spdlog::debug("fusion: batch of emitter {}: {} measurements ({} late) in {:.3f} s, {}",
                    r.emitter_id, r.measurements, r.late, r.solve_s, estimation::ToString(st));
    }
    // Late data that arrived during the solve goes in the next one.
    Batch(/*periodic=*/false);
  }

  void Gauges() {
    Health& h = s_.health();
    h.Set("held", core_->held());
    h.Set("missing", core_->missing());
    h.Set("emitters", core_->emitters());
    h.Set("journal_syncs", core_->journal().syncs());
    h.Set("journal_io_errors", core_->journal().io_errors());
    // The slowest batch solve and the largest one (residuals) since the last report: flat over
    // hours because the smoother summarises the past (docs/estimation.md).
    h.Set("batch_solve_us", solve_us_max_);
    h.Set("batch_residuals", residuals_max_);
    solve_us_max_ = 0;
    residuals_max_ = 0;
    msg::DeliveryReport report;
    report.node_id(s_.node_id());
    report.stamp_ns(s_.clock().Valid() ? s_.clock().NowNs() : WallNowNs());
    for (const auto& d : core_->Deliveries()) {
      if (report.vehicles().size() >= 32) break;
      msg::VehicleDelivery v;
      v.vehicle_id(d.vehicle_id);
      v.highest_seq(d.highest_seq);
      v.held(d.held);
      v.live(d.live);
      v.late(d.late);
      v.missing(d.missing);
      v.no_pose(d.no_pose);
      v.invalid(d.invalid);
      v.lost_at_source(d.lost_at_source);
      report.vehicles().push_back(v);
    }
    delivery_writer_->Write(report);
  }

  static constexpr size_t kFlushBytes = 32 * 1024;
  uint64_t solve_us_max_ = 0, residuals_max_ = 0;  // since the last Gauges()

  Service& s_;
  NodeOptions options_;
  SystemClock wall_;
  std::unique_ptr<FusionCore> core_;
  std::unique_ptr<dds::Reader<msg::RssiMeasurement>> rssi_reader_;
  std::unique_ptr<dds::Reader<msg::MeasurementBatch>> batch_reader_;
  std::unique_ptr<dds::Reader<msg::Heartbeat>> heartbeat_reader_;
  std::unique_ptr<dds::Writer<msg::TargetEstimate>> estimate_writer_;
  std::unique_ptr<dds::Writer<msg::BackfillRequest>> request_writer_;
  std::unique_ptr<dds::Writer<msg::DeliveryReport>> delivery_writer_;
  dds::Notifier results_ready_;
  std::unique_ptr<BatchWorker> worker_;
  int64_t min_interval_ns_ = 0;
  int64_t refresh_ns_ = 0;
  std::vector<msg::TargetEstimate> estimates_;
  std::vector<msg::BackfillRequest> requests_out_;
  std::vector<BatchJob> jobs_;
  std::vector<BatchResult> results_;
  std::atomic<uint64_t>* estimates_ukf_ = nullptr;
  std::atomic<uint64_t>* estimates_batch_ = nullptr;
  std::atomic<uint64_t>* estimates_batch_repeats_ = nullptr;
  std::map<uint32_t, msg::TargetEstimate> batch_latest_;  // per emitter, for RepeatBatches()
  std::atomic<uint64_t>* batch_runs_ = nullptr;
  std::atomic<uint64_t>* batch_failures_ = nullptr;
  std::atomic<uint64_t>* requests_ = nullptr;
  std::atomic<uint64_t>* publish_failed_ = nullptr;
};

}  // namespace

std::unique_ptr<Node> MakeFusionNode(Service& s) { return std::make_unique<FusionNode>(s); }

}  // namespace meshsense::fusion
