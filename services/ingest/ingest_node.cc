// meshsense-ingest: one per aircraft. RF receiver serial line -> journal -> RssiMeasurement, and
// BackfillRequest -> MeasurementBatch from the journal (docs/architecture.md, "Nothing lost").
//
// Threads: a reader thread owns the serial port (open, raw mode, reopen with backoff) and runs
// each read's bytes through IngestCore itself (parse, stamp, pose, journal, then publish): one
// thread hop less per line than handing bytes to the loop, which matters for latency on a small
// computer. The loop thread feeds the core VehicleState and BackfillRequest and sends backfill
// chunks; a mutex serialises the two threads' use of the core.

#include "services/ingest/ingest_node.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/io/serial.h"
#include "common/service/journal_config.h"
#include "common/service/service.h"
#include "common/util/thread.h"
#include "services/ingest/ingest_core.h"

namespace meshsense::ingest {
namespace {

IngestOptions ReadOptions(Service& s) {
  const Config& c = s.section();
  IngestOptions o;
  o.node_id = s.node_id();
  const uint32_t vid = c.GetInRange<uint32_t>("vehicle_id", 0, 0, 1000000);
  o.vehicle_id = vid != 0 ? vid : s.node_id();
  if (o.vehicle_id == 0)
    c.Fail("vehicle_id", "must be >= 1 (aircraft number; defaults to node_id, which is 0 here)");
  o.max_line_bytes = c.GetInRange<uint32_t>("max_line_bytes", 80, 16, 4096);
  const std::string format = c.GetChoice("format", "auto", {"auto", "433", "wifi"});
  o.parser.format = format == "433"    ? receiver::Format::k433
                    : format == "wifi" ? receiver::Format::kWifi
                                       : receiver::Format::kAuto;
  o.parser.max_emitter_id = c.GetInRange<uint32_t>("max_emitter_id", 65535, 0, 0x7fffffff);
  const auto dbm = c.GetList<double>("wifi_dbm_range", {-130.0, 20.0});
  if (dbm.size() != 2 || dbm[0] >= dbm[1])
    c.Fail("wifi_dbm_range", "must be [min, max] with min < max");
  o.parser.wifi_min_dbm = static_cast<float>(dbm[0]);
  o.parser.wifi_max_dbm = static_cast<float>(dbm[1]);
  const auto macs = c.Sections("wifi_macs");
  for (size_t i = 0; i < macs.size(); ++i) {
    const std::string mac = macs[i].Require<std::string>("mac");
    uint64_t m = 0;
    if (!receiver::ParseMac(mac, &m)) macs[i].Fail("mac", "is not a MAC (aa:bb:cc:dd:ee:ff)");
    o.parser.macs.emplace_back(m, macs[i].Require<uint32_t>("emitter_id"));
  }
  o.pose_window_s = c.GetInRange<double>("pose_window_s", 0.5, 0.0, 60.0);
  o.pose_extrapolate_s = c.GetInRange<double>("pose_extrapolate_s", 2.0, 0.0, 60.0);
  // Sync 0: every batch of lines is on stable storage (fdatasync) before it is published, so a
  // power cut never loses a published measurement nor lets the restarted ingest reuse its seq
  // (docs/datapath.md); a period > 0 trades that for fewer syncs. Retention: at most about
  // journal_retain_segments * journal_segment_bytes on disk (1 GiB by default), and backfill
  // reaches back as far as that holds.
  o.journal = ReadJournalOptions(
      c, {"ingest-" + std::to_string(o.vehicle_id) + ".journal", 0.0, /*retain_segments=*/16});
  o.backfill_rate_hz = c.GetInRange<double>("backfill_rate_hz", 1000.0, 1.0, 1e6);
  o.limits = s.limits();
  return o;
}

class IngestNode final : public Node {
 public:
  explicit IngestNode(Service& s)
      : s_(s),
        options_(ReadOptions(s)),
        device_(s.section().Get<std::string>("device", "/dev/ttyUSB0")),
        baud_(s.section().Get<int>("baud", 57600)),
        reopen_min_s_(s.section().GetInRange<double>("reopen_min_s", 0.1, 0.001, 60.0)),
        reopen_max_s_(s.section().GetInRange<double>("reopen_max_s", 5.0, 0.001, 600.0)),
        backfill_tick_s_(s.section().GetInRange<double>("backfill_tick_s", 0.01, 0.001, 1.0)) {
    if (!io::IsSupportedBaud(baud_))
      s.section().Fail("baud", "is not a standard termios rate (9600, 57600, 115200, ...)");
    // Every key is read: reject typos before touching the disk or the device.
    s.config().Finish();
    core_ = std::make_unique<IngestCore>(options_, s.health());
    rssi_writer_ = std::make_unique<dds::Writer<msg::RssiMeasurement>>(s.participant());
    batch_writer_ = std::make_unique<dds::Writer<msg::MeasurementBatch>>(s.participant());
    vehicle_reader_ = std::make_unique<dds::Reader<msg::VehicleState>>(s.participant());
    backfill_reader_ = std::make_unique<dds::Reader<msg::BackfillRequest>>(s.participant());
    published_ = &s.health().Counter("published");
    publish_failed_ = &s.health().Counter("publish_failed");
    device_opens_ = &s.health().Counter("device_opens");
    s.health().Counter("device_lost");
    s.health().Counter("device_open_failed");

    s.loop().OnData(*vehicle_reader_, [this](const msg::VehicleState& v, const auto& info) {
      if (!s_.Entitled(vehicle_reader_->WriterNode(info), v.vehicle_id(), "VehicleState")) return;
      std::lock_guard<std::mutex> lock(core_mutex_);
      core_->OnVehicleState(v, s_.ValidationNowNs());
    });
    s.loop().OnData(*backfill_reader_, [this](const msg::BackfillRequest& r, const auto& info) {
      // Only the ground station (node 0) asks for backfill.
      if (!s_.Entitled(backfill_reader_->WriterNode(info), 0, "BackfillRequest")) return;
      std::lock_guard<std::mutex> lock(core_mutex_);
      core_->OnBackfillRequest(r, s_.ValidationNowNs());
    });
    s.loop().Every(wall_, backfill_tick_s_, [this] { Backfill(); });
    s.loop().Every(wall_, 1.0, [this] {
      std::lock_guard<std::mutex> lock(core_mutex_);
      s_.health().Set("journal_syncs", core_->journal().syncs());
      s_.health().Set("journal_io_errors", core_->journal().io_errors());
      // Who this node can reach for backfill: a match lost while the other side keeps it is
      // the stall of docs/operations.md "Rediscovery"; the gauges and the log line show it.
      const int requesters = backfill_reader_->Matched(), answered = batch_writer_->Matched();
      s_.health().Set("backfill_requesters_matched", requesters);
      s_.health().Set("backfill_answer_readers_matched", answered);
      if (requesters != requesters_matched_ || answered != answer_readers_matched_)
        spdlog::debug("ingest: {} backfill requesters, {} answer readers matched", requesters,
                      answered);
      requesters_matched_ = requesters;
      answer_readers_matched_ = answered;
    });
    // First open now, so that READY means "reading" when the device is there.
    TryOpen();
    reader_ = StartThread("ingest-reader", ThreadPolicy::kExit, [this] { ReaderThread(); });
    spdlog::debug("ingest: vehicle {}, device {} at {} baud, journal {} (seq continues at {})",
                  options_.vehicle_id, device_, baud_, options_.journal.path,
                  core_->last_seq() + 1);
  }

  ~IngestNode() override { StopReader(); }

  void Shutdown() override {
    StopReader();
    std::lock_guard<std::mutex> lock(core_mutex_);
    core_->Sync();
  }

 private:
  bool TryOpen() {
    std::string error;
    if (port_.Open(device_, baud_, &error)) {
      device_opens_->fetch_add(1);
      // Lines buffered while nobody read would get the wrong arrival time (and pose), and the
      // first may be the tail of a line a previous reader took half of: start fresh.
      if (const size_t stale = port_.FlushInput(); stale > 0) {
        s_.health().Counter("stale_bytes_flushed").fetch_add(stale);
        spdlog::info("ingest: dropped {} bytes buffered before the device was opened", stale);
      }
      s_.health().SetState(msg::STATE_OK);
      spdlog::info("ingest: reading {} at {} baud", device_, baud_);
      return true;
    }
    s_.health().SetState(msg::STATE_DEGRADED, "receiver device not open");
    s_.health().Reject("device_open_failed", "cannot open the receiver: " + error);
    return false;
  }

  void ReaderThread() {
    double backoff = reopen_min_s_;
    char buf[4096];
    while (!stop_.load()) {
      if (!port_.is_open()) {
        if (!TryOpen()) {
          std::unique_lock<std::mutex> lock(mutex_);
          cv_.wait_for(lock, std::chrono::duration<double>(backoff),
                       [this] { return stop_.load(); });
          backoff = std::min(backoff * 2, reopen_max_s_);
          continue;
        }
        backoff = reopen_min_s_;
      }
      const ssize_t n = port_.Read(buf, sizeof(buf), 100);
      if (n == 0) continue;
      if (n < 0) {
        {
          std::lock_guard<std::mutex> lock(core_mutex_);
          core_->OnDeviceLost();
        }
        s_.health().Reject("device_lost", "receiver device " + device_ + " went away; reopening");
        s_.health().SetState(msg::STATE_DEGRADED, "receiver device lost");
        continue;
      }
      const int64_t stamp = s_.clock().NowNs();
      backlog_.store(static_cast<size_t>(n) == sizeof(buf));  // more is waiting in the port
      {
        std::lock_guard<std::mutex> lock(core_mutex_);
        core_->OnBytes(buf, static_cast<size_t>(n), stamp, &out_);  // journalled on return
      }
      for (const auto& m : out_) {
        CountWrite(rssi_writer_->Write(m), *published_, *publish_failed_);
      }
    }
  }

  void StopReader() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_.store(true);
    }
    cv_.notify_all();
    if (reader_.joinable()) reader_.join();
  }

  void Backfill() {
    // Live data first: while the port has a backlog, backfill waits.
    if (backlog_.load()) return;
    while (true) {
      {
        std::lock_guard<std::mutex> lock(core_mutex_);
        if (!core_->NextBackfillChunk(SteadyNowNs(), s_.clock().NowNs(), &batch_)) return;
      }
      if (!batch_writer_->Write(batch_)) publish_failed_->fetch_add(1, std::memory_order_relaxed);
    }
  }

  Service& s_;
  IngestOptions options_;
  std::string device_;
  int baud_;
  double reopen_min_s_, reopen_max_s_, backfill_tick_s_;
  int requesters_matched_ = -1, answer_readers_matched_ = -1;
  SystemClock wall_;
  std::unique_ptr<IngestCore> core_;
  std::unique_ptr<dds::Writer<msg::RssiMeasurement>> rssi_writer_;
  std::unique_ptr<dds::Writer<msg::MeasurementBatch>> batch_writer_;
  std::unique_ptr<dds::Reader<msg::VehicleState>> vehicle_reader_;
  std::unique_ptr<dds::Reader<msg::BackfillRequest>> backfill_reader_;
  std::atomic<uint64_t>* published_ = nullptr;
  std::atomic<uint64_t>* publish_failed_ = nullptr;
  std::atomic<uint64_t>* device_opens_ = nullptr;

  std::mutex core_mutex_;  // the reader thread and the loop thread share core_

  io::SerialPort port_;  // reader thread only (after construction)
  std::thread reader_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> backlog_{false};
  std::mutex mutex_;  // for cv_ (the reader's back-off wait)
  std::condition_variable cv_;
  std::vector<msg::RssiMeasurement> out_;  // reader thread
  msg::MeasurementBatch batch_;            // loop thread
};

}  // namespace

std::unique_ptr<Node> MakeIngestNode(Service& s) { return std::make_unique<IngestNode>(s); }

}  // namespace meshsense::ingest
