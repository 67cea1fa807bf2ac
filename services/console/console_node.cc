#include "services/console/console_node.h"

#include <httplib.h>

#include <spdlog/spdlog.h>

#include "common/util/search_areas.h"
#include "common/util/thread.h"
#include "services/console/assets.h"

namespace meshsense::console {

namespace {

// The page fetches only from the console itself: the browser enforces it too.
constexpr const char* kSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

ConsoleOptions OptionsFrom(const Config& c) {
  ConsoleOptions o;
  o.stale_s = c.GetInRange<double>("stale_s", o.stale_s, 0.2, 60.0);
  o.moved_window_s = c.GetInRange<double>("moved_window_s", o.moved_window_s, 1.0, 3600.0);
  o.track_points = c.GetInRange<size_t>("track_points", o.track_points, 16, 100000);
  o.track_spacing_m = c.GetInRange<double>("track_spacing_m", o.track_spacing_m, 0.1, 1000.0);
  o.history_points = c.GetInRange<size_t>("history_points", o.history_points, 16, 100000);
  if (c.Has("base")) {
    const auto b = c.GetList<double>("base", {});
    if (b.size() != 3) c.Fail("base", "expected [x_m, y_m, z_m]");
    o.base = std::array<double, 3>{b[0], b[1], b[2]};
  }
  for (const SearchArea& a : ReadSearchAreas(c)) {
    SearchPrior sp;
    sp.emitter_id = a.emitter_id;
    sp.x_m = a.x_m;
    sp.y_m = a.y_m;
    sp.sigma_m = a.sigma_m;
    o.priors.push_back(sp);
  }
  return o;
}

}  // namespace

void FrameHub::Publish(std::string frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_ = std::make_shared<const std::string>(std::move(frame));
    ++seq_;
  }
  cv_.notify_all();
}

bool FrameHub::Wait(uint64_t* seq, std::shared_ptr<const std::string>* frame, double timeout_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool got = cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                [&] { return stopped_ || (frame_ && seq_ > *seq); });
  if (!got || stopped_) return false;
  *seq = seq_;
  *frame = frame_;
  return true;
}

std::shared_ptr<const std::string> FrameHub::Latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frame_;
}

void FrameHub::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }
  cv_.notify_all();
}

bool FrameHub::stopped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

ConsoleNode::ConsoleNode(Service& s)
    : s_(s),
      vehicles_(s.participant()),
      plans_(s.participant()),
      estimates_(s.participant()),
      links_(s.participant()),
      models_(s.participant()),
      heartbeats_(s.participant()),
      health_(s.participant()),
      delivery_(s.participant()) {
  const Config& c = s.section();
  std::string error;
  const std::string listen = c.Get<std::string>("listen", "127.0.0.1:8080");
  auto addr = ParseListen(listen, &error);
  if (!addr) c.Fail("listen", error);
  listen_ = *addr;
  const double update_hz = c.GetInRange<double>("update_hz", 4.0, 2.0, 50.0);
  max_clients_ = c.GetInRange<size_t>("max_clients", 16, 1, 256);
  state_ = std::make_unique<ConsoleState>(OptionsFrom(c));
  if (listen_.AllInterfacesOrExternal())
    spdlog::warn(
        "console listens on {}, not a loopback address: anyone who reaches it sees the "
        "mission (there is no authentication)",
        listen);

  Subscribe(vehicles_, &ConsoleState::OnVehicleState, "rejected_vehicle_states");
  Subscribe(plans_, &ConsoleState::OnPlan, "rejected_plans");
  Subscribe(estimates_, &ConsoleState::OnEstimate, "rejected_estimates");
  Subscribe(links_, &ConsoleState::OnLinkStatus, "rejected_link_statuses");
  Subscribe(models_, &ConsoleState::OnLinkModel, "rejected_link_models");
  Subscribe(heartbeats_, &ConsoleState::OnHeartbeat, "rejected_heartbeats");
  Subscribe(health_, &ConsoleState::OnHealth, "rejected_health");
  Subscribe(delivery_, &ConsoleState::OnDelivery, "rejected_delivery_reports");
  for (const char* name : {"samples", "frames", "http_requests", "http_rejected", "sse_clients"})
    s.health().Counter(name);
  s.loop().Every(wall_, 1.0 / update_hz, [this] { PublishFrame(); });
  PublishFrame();

  http_ = std::make_unique<httplib::Server>();
  const size_t threads = max_clients_ + 4;
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  // Small writes (headers, then the body; one event per frame) go out at once, not after the
  // peer's delayed ACK.
  http_->set_tcp_nodelay(true);
  http_->set_keep_alive_timeout(5);
  http_->set_read_timeout(5);
  http_->set_write_timeout(5);
  Routes();
  if (!http_->bind_to_port(listen_.host, listen_.port))
    throw std::runtime_error("cannot listen on " + listen +
                             " (address in use, or not an address of this machine)");
  http_thread_ =
      StartThread("console-http", ThreadPolicy::kExit, [this] { http_->listen_after_bind(); });
  spdlog::info("console on http://{}:{}/", listen_.host, listen_.port);
}

ConsoleNode::~ConsoleNode() { Shutdown(); }

void ConsoleNode::Shutdown() {
  hub_.Stop();
  if (http_) http_->stop();
  if (http_thread_.joinable()) http_thread_.join();
}

template <class T>
void ConsoleNode::Subscribe(dds::Reader<T>& reader, bool (ConsoleState::*on)(const T&, int64_t),
                            const char* kind) {
  s_.loop().OnData(reader, [this, on, kind](const T& sample, const auto&) {
    if (((*state_).*on)(sample, SteadyNowNs()))
      s_.health().Counter("samples").fetch_add(1);
    else
      s_.health().Reject(kind, std::string("malformed ") + dds::TopicTraits<T>::kName + " dropped");
  });
}

void ConsoleNode::PublishFrame() {
  const int64_t steady = SteadyNowNs(), wall = WallNowNs();
  nlohmann::json j = state_->Snapshot(steady);
  // The page measures how long a change took to show: receipt time on the wall clock it shares
  // with the browser (same machine).
  const int64_t pending = j.value("pending_since_ns", int64_t{0});
  j["server_ms"] = static_cast<double>(wall) * 1e-6;
  j["pending_since_ms"] =
      pending == 0 ? nlohmann::json(nullptr)
                   : nlohmann::json(static_cast<double>(wall - (steady - pending)) * 1e-6);
  j.erase("pending_since_ns");
  j["node_id"] = s_.node_id();
  hub_.Publish(j.dump());
  s_.health().Counter("frames").fetch_add(1);
}

void ConsoleNode::Routes() {
  auto common = [](httplib::Response& res) {
    res.set_header("Content-Security-Policy", kSecurityPolicy);
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Referrer-Policy", "no-referrer");
    res.set_header("Cache-Control", "no-store");
  };
  for (size_t i = 0; i < kAssetCount; ++i) {
    const Asset& a = kAssets[i];
    const std::string path = std::string(a.path) == "/index.html" ? "/" : a.path;
    http_->Get(path, [this, &a, common](const httplib::Request&, httplib::Response& res) {
      s_.health().Counter("http_requests").fetch_add(1);
      common(res);
      res.set_content(reinterpret_cast<const char*>(a.data), a.size,
                      std::string(a.content_type) + "; charset=utf-8");
    });
  }
  http_->Get("/state", [this, common](const httplib::Request&, httplib::Response& res) {
    s_.health().Counter("http_requests").fetch_add(1);
    common(res);
    auto f = hub_.Latest();
    res.set_content(f ? *f : std::string("{}"), "application/json");
  });
  http_->Get("/events", [this, common](const httplib::Request&, httplib::Response& res) {
    s_.health().Counter("http_requests").fetch_add(1);
    common(res);
    if (clients_.fetch_add(1) >= static_cast<int>(max_clients_)) {
      clients_.fetch_sub(1);
      s_.health().Reject("http_rejected", "too many event-stream clients");
      res.status = 503;
      res.set_content("too many clients\n", "text/plain");
      return;
    }
    s_.health().Set("sse_clients", static_cast<uint64_t>(clients_.load()));
    uint64_t seq = 0;
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, seq](size_t, httplib::DataSink& sink) mutable {
          std::shared_ptr<const std::string> frame;
          if (hub_.Wait(&seq, &frame, 1.0)) {
            const std::string msg = "data: " + *frame + "\n\n";
            return sink.write(msg.data(), msg.size());
          }
          if (hub_.stopped()) {
            sink.done();
            return false;
          }
          static const std::string keepalive = ": keepalive\n\n";
          return sink.write(keepalive.data(), keepalive.size());
        },
        [this](bool) {
          clients_.fetch_sub(1);
          s_.health().Set("sse_clients", static_cast<uint64_t>(clients_.load()));
        });
  });
  http_->set_error_handler([this, common](const httplib::Request& req, httplib::Response& res) {
    if (res.status == 404 || res.status == 400 || res.status == 405)
      s_.health().Reject("http_rejected", "HTTP " + std::to_string(res.status) + " for " +
                                              req.method + " " + req.path.substr(0, 80));
    common(res);
  });
}

}  // namespace meshsense::console
