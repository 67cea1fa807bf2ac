#include "tests/integration/datapath/datapath_harness.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/io/journal.h"
#include "common/models/rssi.h"
#include "common/util/clock.h"

namespace meshsense::testing {

uint32_t PrivateDomain() {
  // Fast DDS maps domains 0..232 to UDP ports; spread tests by pid, away from 0 (the default).
  return 1 + static_cast<uint32_t>(getpid()) % 200;
}

void Path::At(double t, double* x, double* y, double* psi) const {
  const double w = speed_mps / radius_m;  // clockwise seen from above: heading = bearing + pi/2
  const double a = w * t;
  *x = cx + radius_m * std::cos(a);
  *y = cy + radius_m * std::sin(a);
  *psi = std::remainder(a + M_PI / 2, 2 * M_PI);
}

Flight::Flight(dds::Participant& p, uint32_t vehicle, std::vector<Emitter> emitters,
               double line_rate_hz, uint32_t seed)
    : writer_(p, dds::EndpointOptions::AsNode(vehicle)),
      vehicle_(vehicle),
      emitters_(std::move(emitters)),
      line_rate_hz_(line_rate_hz),
      rng_(seed) {}

Flight::~Flight() { Stop(); }

void Flight::Start(const std::string& link) {
  link_ = link;
  Replug();
  t0_s_ = SteadyNowNs() * 1e-9;
  thread_ = std::thread([this] { Run(); });
}

void Flight::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void Flight::Unplug() {
  std::lock_guard<std::mutex> lock(pty_mutex_);
  pty_.reset();
  std::filesystem::remove(link_);
}

void Flight::Replug() {
  auto pty = std::make_unique<io::PseudoTerminal>(115200);
  const std::string tmp = link_ + ".new";
  std::filesystem::remove(tmp);
  std::filesystem::create_symlink(pty->slave_path(), tmp);
  std::filesystem::rename(tmp, link_);  // atomic: the reader sees the old device or the new one
  std::lock_guard<std::mutex> lock(pty_mutex_);
  pty_ = std::move(pty);
}

void Flight::WriteRaw(const std::string& bytes) {
  std::lock_guard<std::mutex> lock(pty_mutex_);
  if (pty_) pty_->Write(bytes);
}

std::map<uint32_t, uint64_t> Flight::lines_per_emitter() const {
  std::lock_guard<std::mutex> lock(count_mutex_);
  return per_emitter_;
}

void Flight::Run() {
  std::normal_distribution<double> noise(0.0, models::kSigmaDb);
  const double state_period = 0.05, line_period = 1.0 / line_rate_hz_;
  double next_state = 0, next_line = 0;
  size_t k = 0;
  while (!stop_.load()) {
    const double t = SteadyNowNs() * 1e-9 - t0_s_;
    double x, y, psi;
    path_.At(t, &x, &y, &psi);
    if (t >= next_state) {
      msg::VehicleState v;
      v.vehicle_id(vehicle_);
      v.node_id(vehicle_);
      v.stamp_ns(WallNowNs());
      v.x_m(x);
      v.y_m(y);
      v.z_m(path_.altitude_m);
      v.psi_rad(psi);
      v.speed_mps(path_.speed_mps);
      v.turn_rate_rps(path_.speed_mps / path_.radius_m);
      v.mode(msg::MODE_OFFBOARD);
      writer_.Write(v);
      next_state += state_period;
    }
    if (t >= next_line) {
      next_line += line_period;
      if (writing_.load()) {
        const Emitter& e = emitters_[k++ % emitters_.size()];
        const models::Vec4 truth(e.x_m, e.y_m, e.kappa, e.alpha);
        const double dbm = models::RssiPredict(truth, models::Vec3(x, y, path_.altitude_m));
        const int byte = models::DbmToReceiverByte(dbm + noise(rng_));
        const std::string line = std::to_string(e.id) + "," + std::to_string(byte) + "\r\n";
        bool ok = false;
        {
          std::lock_guard<std::mutex> lock(pty_mutex_);
          if (pty_) ok = pty_->Write(line);
        }
        if (ok) {
          lines_.fetch_add(1);
          std::lock_guard<std::mutex> lock(count_mutex_);
          ++per_emitter_[e.id];
        }
      }
    }
    const double wake = std::min(next_state, next_line);
    const double now = SteadyNowNs() * 1e-9 - t0_s_;
    if (wake > now) std::this_thread::sleep_for(std::chrono::duration<double>(wake - now));
  }
}

HealthWatch::HealthWatch(dds::Participant& p) : reader_(p), waiter_(reader_.data_condition()) {}

void HealthWatch::Poll(double wait_s) {
  waiter_.Wait(wait_s);
  msg::ServiceHealth h;
  while (reader_.Take(h)) {
    const std::string service = h.service().to_string();
    auto& m = latest_[service];
    for (const auto& c : h.counters()) m[c.name().to_string()] = c.value();
    ++generation_[service];
  }
}

bool HealthWatch::WaitFor(const std::string& service,
                          const std::function<bool(const std::map<std::string, uint64_t>&)>& pred,
                          double timeout_s) {
  const double deadline = NowS() + timeout_s;
  while (true) {
    auto it = latest_.find(service);
    if (it != latest_.end() && pred(it->second)) return true;
    if (NowS() > deadline) return false;
    Poll(0.2);
  }
}

std::map<std::string, uint64_t> HealthWatch::Fresh(const std::string& service, double timeout_s) {
  const uint64_t g = generation_[service];
  const double deadline = NowS() + timeout_s;
  while (generation_[service] <= g + 1 && NowS() < deadline) Poll(0.2);
  return latest_[service];
}

uint64_t HealthWatch::Get(const std::string& service, const std::string& counter) {
  auto& m = latest_[service];
  auto it = m.find(counter);
  return it == m.end() ? 0 : it->second;
}

EstimateWatch::EstimateWatch(dds::Participant& p) : reader_(p) {
  thread_ = std::thread([this] { Run(); });
}

EstimateWatch::~EstimateWatch() {
  stop_.store(true);
  thread_.join();
}

void EstimateWatch::Run() {
  dds::Waiter waiter(reader_.data_condition());
  msg::TargetEstimate e;
  while (!stop_.load()) {
    waiter.Wait(0.1);
    while (reader_.Take(e)) {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_[{e.emitter_id(), static_cast<int>(e.estimator())}] = e;
      if (e.estimator() == msg::ESTIMATOR_UKF) history_[e.emitter_id()].push_back(e);
    }
  }
}

bool EstimateWatch::WaitFor(const std::function<bool(EstimateWatch&)>& pred, double timeout_s) {
  const double deadline = NowS() + timeout_s;
  while (true) {
    if (pred(*this)) return true;
    if (NowS() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling our own thread's data
  }
}

std::optional<msg::TargetEstimate> EstimateWatch::Latest(uint32_t emitter, msg::Estimator e) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = latest_.find({emitter, static_cast<int>(e)});
  if (it == latest_.end()) return std::nullopt;
  return it->second;
}

std::vector<msg::TargetEstimate> EstimateWatch::History(uint32_t emitter) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = history_.find(emitter);
  return it == history_.end() ? std::vector<msg::TargetEstimate>{} : it->second;
}

ServiceProcess::ServiceProcess(const std::string& name, const std::string& config)
    : name_(name), config_(config) {}

ServiceProcess::~ServiceProcess() {
  if (process_ && process_->Running()) Kill();
}

bool ServiceProcess::Start(double timeout_s) {
  if (process_) logs_ += process_->Stderr();
  notify_ = std::make_unique<NotifySocket>();
  process_ = std::make_unique<Process>(
      std::vector<std::string>{BinDir() + "/meshsense-" + name_, "--config", config_},
      std::map<std::string, std::string>{{"NOTIFY_SOCKET", notify_->path()}});
  return notify_->WaitFor("READY=1", timeout_s);
}

int ServiceProcess::Stop(double timeout_s) {
  if (!process_) return -1;
  process_->Signal(SIGTERM);
  auto rc = process_->Wait(timeout_s);
  if (!rc) {
    process_->Signal(SIGKILL);
    rc = process_->Wait(5);
    return -2;
  }
  return *rc;
}

void ServiceProcess::Kill() {
  if (!process_) return;
  process_->Signal(SIGKILL);
  process_->Wait(5);
}

std::string ServiceProcess::Log() const { return logs_ + (process_ ? process_->Stderr() : ""); }

std::string SecurityYaml(const std::string& pki, uint32_t node) {
  if (pki.empty()) return "";
  const std::string me = pki + "/node-" + std::to_string(node);
  return "  security:\n    ca: " + pki + "/ca.pem\n    certificate: " + me +
         "/cert.pem\n    private_key: " + me + "/key.pem\n    governance: " + pki +
         "/governance.p7s\n    permissions: " + me + "/permissions.p7s\n";
}

dds::DdsOptions NodeOptions(uint32_t domain, uint32_t node, const std::string& pki) {
  dds::DdsOptions o;
  o.domain_id = domain;
  o.node_id = node;
  o.name = "datapath-test-" + std::to_string(node);
  if (pki.empty()) return o;
  const std::string me = pki + "/node-" + std::to_string(node);
  o.security_ca = pki + "/ca.pem";
  o.security_cert = me + "/cert.pem";
  o.security_key = me + "/key.pem";
  o.security_governance = pki + "/governance.p7s";
  o.security_permissions = me + "/permissions.p7s";
  return o;
}

std::string Rig::Common(uint32_t node) const {
  return "health_period_s: 0.2\ndds:\n  domain_id: " + std::to_string(domain) + "\n" +
         SecurityYaml(pki, node);
}

Rig::Rig(const std::string& tag, const std::string& extra_ingest, const std::string& extra_fusion,
         const std::string& pki_dir, uint32_t rig_node)
    : dir(MakeTempDir(tag)), pki(pki_dir), domain(PrivateDomain()) {
  device = dir + "/ttyRF0";
  ingest_journal = dir + "/ingest-1.journal";
  fusion_journal = dir + "/fusion.journal";
  {
    std::ofstream f(dir + "/ingest.yaml");
    f << "node_id: 1\n"
      << Common(1) << "ingest:\n  device: " << device
      << "\n  baud: 115200\n  journal: " << ingest_journal
      << "\n  reopen_min_s: 0.05\n  reopen_max_s: 0.2\n  wifi_macs:\n"
         "    - {mac: \"0a:1b:2c:3d:4e:5f\", emitter_id: 77}\n"
      << extra_ingest;
  }
  {
    std::ofstream f(dir + "/fusion.yaml");
    f << "node_id: 0\nlog_level: debug\n"
      << Common(0) << "fusion:\n  journal: " << fusion_journal
      << "\n  batch_period_s: 1.0\n  estimate_min_interval_s: 0.05\n  backfill_period_s: 0.1\n"
      << extra_fusion;
  }
  participant = std::make_unique<dds::Participant>(NodeOptions(domain, rig_node, pki));
  ingest = std::make_unique<ServiceProcess>("ingest", dir + "/ingest.yaml");
  fusion = std::make_unique<ServiceProcess>("fusion", dir + "/fusion.yaml");
}

std::vector<io::SampleRecord> ReadJournal(const std::string& path, uint32_t kind) {
  std::vector<io::SampleRecord> out;
  io::JournalOptions o;
  o.path = path;
  o.kind = kind;
  o.sync_interval_s = 0;
  o.max_record_bytes = io::kSampleRecordBytes;
  io::Journal j(o, [&](uint64_t, const char* p, size_t n) {
    io::SampleRecord r;
    if (io::DecodeSample(p, n, &r)) out.push_back(r);
  });
  return out;
}

double PositionError(const msg::TargetEstimate& e, const Emitter& truth) {
  return std::hypot(e.mean()[0] - truth.x_m, e.mean()[1] - truth.y_m);
}

}  // namespace meshsense::testing
