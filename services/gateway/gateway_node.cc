#include "services/gateway/gateway_node.h"
#include "common/io/serial.h"
#include "common/util/thread.h"

#include <poll.h>

#include <cmath>

#include <spdlog/spdlog.h>

namespace meshsense::gateway {

namespace {

uint32_t ParseCanWord(const Config& c, const std::string& key, const std::string& fallback) {
  const std::string text = c.Get<std::string>(key, fallback);
  try {
    size_t used = 0;
    const unsigned long v = std::stoul(text, &used, 0);
    if (used != text.size() || v > 0xFFFFFFFFul) throw std::invalid_argument(text);
    return static_cast<uint32_t>(v);
  } catch (const std::exception&) {
    c.Fail(key, "expected an integer such as \"0x7FF\" or \"2047\", got '" + text + "'");
  }
}

GatewayConfig WithLimits(GatewayConfig c, const validate::Limits& limits) {
  c.params.limits = limits;
  return c;
}

}  // namespace

GatewayConfig GatewayConfig::FromConfig(const Config& g, uint32_t node_id) {
  GatewayConfig c;
  GatewayParams& p = c.params;
  const uint32_t vehicle = g.GetInRange<uint32_t>("vehicle_id", 0, 0, 255);
  p.vehicle_id = vehicle == 0 ? node_id : vehicle;
  if (p.vehicle_id == 0)
    g.Fail("vehicle_id", "is 0 and so is the node id: the gateway runs on aircraft n >= 1");
  const std::string airframe =
      g.GetChoice("airframe", "tempest", {"tempest", "skywalker-x8", "skywalker"});
  p.airframe = models::Airframe::ByName(airframe);
  c.autopilot = g.GetChoice("autopilot", "serial", {"serial", "udp", "can"});
  const Config origin = g.Section("origin");
  c.origin.lat_deg =
      origin.GetInRange<double>("lat_deg", protocol::kDefaultOrigin.lat_deg, -90.0, 90.0);
  c.origin.lon_deg =
      origin.GetInRange<double>("lon_deg", protocol::kDefaultOrigin.lon_deg, -180.0, 180.0);
  c.origin.alt_m =
      origin.GetInRange<double>("alt_m", protocol::kDefaultOrigin.alt_m, -500.0, 9000.0);
  p.command_period_s = 1.0 / g.GetInRange<double>("command_rate_hz", 10.0, 0.2, 100.0);
  c.state_period_s = 1.0 / g.GetInRange<double>("state_rate_hz", 10.0, 0.2, 100.0);
  p.plan_horizon_s = g.GetInRange<double>("plan_horizon_s", 10.0, 0.1, 3600.0);
  p.plan_staleness_s = g.GetInRange<double>("plan_staleness_s", 8.0, 0.05, 3600.0);
  p.autopilot_timeout_s = g.GetInRange<double>("autopilot_timeout_s", 1.0, 0.02, 600.0);
  p.heartbeat_period_s = g.GetInRange<double>("heartbeat_period_s", 1.0, 0.05, 60.0);
  p.missed_heartbeats = g.GetInRange<int>("missed_heartbeats", 3, 1, 100);
  p.reconnect_period_s = g.GetInRange<double>("reconnect_period_s", 1.0, 0.05, 600.0);
  p.loiter_radius_m = g.GetInRange<double>("loiter_radius_m", 80.0, 1.0, 10000.0);
  p.loiter_clockwise = g.GetChoice("loiter_direction", "clockwise",
                                   {"clockwise", "counter-clockwise"}) == "clockwise";
  p.command_retry_s = g.GetInRange<double>("command_retry_s", 0.5, 0.02, 60.0);
  p.command_attempts = g.GetInRange<int>("command_attempts", 10, 1, 1000);
  std::string why;
  const std::string key = p.CheckOrder(&why);
  if (!key.empty()) g.Fail(key, why);

  const Config serial = g.Section("serial");
  c.serial_device = serial.Get<std::string>("device", c.serial_device);
  c.serial_baud = serial.GetInRange<int>("baud", 57600, 1200, 4000000);
  if (!io::IsSupportedBaud(c.serial_baud))
    serial.Fail("baud", "is not a standard termios rate (9600, 57600, 115200, 921600, ...)");
  const Config udp = g.Section("udp");
  c.udp_local = udp.Get<std::string>("local", c.udp_local);
  c.udp_remote = udp.Get<std::string>("remote", "");

  const Config mav = g.Section("mavlink");
  const uint32_t sysid = mav.GetInRange<uint32_t>("system_id", 0, 0, 255);
  c.mavlink.system_id = static_cast<uint8_t>(sysid == 0 ? p.vehicle_id : sysid);
  c.mavlink.component_id =
      static_cast<uint8_t>(mav.GetInRange<uint32_t>("component_id", 191, 1, 255));
  const uint32_t target = mav.GetInRange<uint32_t>("target_system", 0, 0, 255);
  c.mavlink.target_system = static_cast<uint8_t>(target == 0 ? c.mavlink.system_id : target);
  c.mavlink.target_component =
      static_cast<uint8_t>(mav.GetInRange<uint32_t>("target_component", 1, 1, 255));
  c.mavlink.local_position = mav.GetChoice("position", "global", {"global", "local"}) == "local";
  c.mavlink.thrust = static_cast<float>(mav.GetInRange<double>("thrust", 0.5, 0.0, 1.0));

  const Config can = g.Section("can");
  c.can_interface = can.Get<std::string>("interface", c.can_interface);
  c.can_socket_path = can.Get<std::string>("socket_path", "");
  if (c.autopilot == "can" && p.vehicle_id > protocol::can::kMaxVehicle)
    g.Fail("vehicle_id", "must be 1..31 for the CAN frame set");
  for (const auto& f : can.Sections("filters"))
    c.can_filters.push_back({ParseCanWord(f, "id", "0"), ParseCanWord(f, "mask", "0")});
  if (c.can_filters.empty())
    c.can_filters.push_back(autopilot::VehicleFilter(static_cast<uint8_t>(p.vehicle_id)));
  return c;
}

std::unique_ptr<autopilot::AutopilotLink> MakeLink(const GatewayConfig& c) {
  const protocol::LocalFrame frame(c.origin);
  if (c.autopilot == "can") {
    auto channel = c.can_socket_path.empty()
                       ? autopilot::MakeSocketCanChannel(c.can_interface, c.can_filters)
                       : autopilot::MakeSeqpacketChannel(c.can_socket_path, c.can_filters);
    return autopilot::MakeCanLink(std::move(channel), static_cast<uint8_t>(c.params.vehicle_id),
                                  frame);
  }
  auto channel = c.autopilot == "udp"
                     ? autopilot::MakeUdpChannel(c.udp_local, c.udp_remote)
                     : autopilot::MakeSerialChannel(c.serial_device, c.serial_baud);
  return autopilot::MakeMavlinkLink(std::move(channel), c.mavlink, frame);
}

GatewayNode::GatewayNode(Service& s)
    : s_(s),
      config_(WithLimits(GatewayConfig::FromConfig(s.section(), s.node_id()), s.limits())),
      core_(config_.params, s.health(), s.clock().Valid() ? s.clock().NowNs() : 0),
      plans_(s.participant()),
      states_(s.participant()),
      link_(MakeLink(config_)) {
  s.config().Finish();  // every key is read: reject typos before connecting or logging
  spdlog::info("vehicle {} ({}), autopilot link: {}", config_.params.vehicle_id,
               config_.params.airframe.name, link_->Describe());
  Connect(false);
  io_ = StartThread("gateway-io", ThreadPolicy::kExit, [this] { IoThread(); });

  s.loop().OnData(plans_, [this](const msg::Plan& plan, const auto& info) {
    // Only aircraft n's planner may fly aircraft n (a Plan is transient local: a foreign one would
    // also be replayed after every restart).
    if (!s_.Entitled(plans_.WriterNode(info), plan.vehicle_id(), "Plan")) return;
    if (!s_.clock().Valid()) {  // no SimClock yet: judge it at the first tick
      if (early_plans_.size() >= kMaxEarlyPlans) early_plans_.erase(early_plans_.begin());
      early_plans_.push_back(plan);
      return;
    }
    core_.OnPlan(plan, s_.clock().NowNs());
  });
  s.loop().OnNotify(notifier_, [this] {
    std::vector<autopilot::ApEvent> events;
    bool broken = false;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      events.swap(queue_);
      broken = link_broken_;
      link_broken_ = false;
    }
    const int64_t now = s_.clock().Valid() ? s_.clock().NowNs() : 0;
    for (const auto& e : events) core_.OnEvent(e, now);
    if (broken) s_.health().Reject("link_broken", "the autopilot link broke: reconnecting");
  });
  s.loop().Every(s.clock(), config_.params.command_period_s, [this] { OnCommandTick(); });
  s.loop().Every(s.clock(), config_.state_period_s, [this] {
    if (auto st = core_.TakeState(s_.node_id())) {
      if (!states_.Write(*st)) s_.health().Counter("state_write_failures")++;
    }
  });
}

GatewayNode::~GatewayNode() { Shutdown(); }

void GatewayNode::Shutdown() {
  stop_.store(true);
  if (io_.joinable()) io_.join();
}

void GatewayNode::Connect(bool reconnect) {
  // Caller holds no lock (constructor) or link_mutex_ (loop thread).
  last_connect_attempt_ns_ = SteadyNowNs();
  if (reconnect) link_->Disconnect();
  std::string err;
  if (link_->Connect(&err)) {
    if (!announced_connected_) spdlog::info("autopilot link open: {}", link_->Describe());
    announced_connected_ = true;
    return;
  }
  announced_connected_ = false;
  s_.health().Counter("connect_failures")++;
  s_.health().Reject("connect_failed", err + " (retrying)");
}

void GatewayNode::IoThread() {
  std::vector<autopilot::ApEvent> events;
  while (!stop_.load()) {
    int fd;
    {
      std::lock_guard<std::mutex> lock(link_mutex_);
      fd = link_->fd();
    }
    if (fd < 0) {
      usleep(20'000);
      continue;
    }
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 20) <= 0) continue;
    bool broken = false;
    {
      std::lock_guard<std::mutex> lock(link_mutex_);
      if (link_->fd() != fd) continue;  // reconnected meanwhile
      if (!link_->Receive(&events)) {
        link_->Disconnect();
        broken = true;
      }
    }
    if (events.empty() && !broken) {
      if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) usleep(20'000);  // no busy loop on hang-up
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      queue_.insert(queue_.end(), events.begin(), events.end());
      link_broken_ = link_broken_ || broken;
    }
    events.clear();
    notifier_.Notify();
  }
}

void GatewayNode::OnCommandTick() {
  if (!s_.clock().Valid()) return;
  for (const auto& p : early_plans_) core_.OnPlan(p, s_.clock().NowNs());
  early_plans_.clear();
  const Actions a = core_.Tick(s_.clock().NowNs());
  std::vector<std::pair<std::string, uint64_t>> counters;
  {
    std::lock_guard<std::mutex> lock(link_mutex_);
    const int64_t retry_ns = static_cast<int64_t>(config_.params.reconnect_period_s * 1e9);
    if (a.reconnect) {
      Connect(true);
    } else if (!link_->connected() && SteadyNowNs() - last_connect_attempt_ns_ >= retry_ns) {
      Connect(false);
    }
    if (link_->connected()) {
      if (a.heartbeat) link_->SendHeartbeat(core_.activity(), core_.flying_epoch());
      if (a.setpoint) link_->SendSetpoint(*a.setpoint);
      if (a.offboard) link_->SendOffboard();
      if (a.loiter) link_->SendLoiter(*a.loiter);
    }
    counters = link_->Counters();
  }
  for (const auto& [name, value] : counters) {
    s_.health().Set(name, value);
    // Datagrams from someone other than the autopilot are ignored by the link; say so in the log.
    if (name == "mav_udp_rejected" && value > udp_rejected_logged_) {
      udp_log_.Warn(name, std::to_string(value - udp_rejected_logged_) +
                              " UDP datagram(s) from a sender other than the autopilot ignored "
                              "(no valid frame from its system and component)");
      udp_rejected_logged_ = value;
    }
    if (name == "mav_udp_peer_changes" && value > udp_peer_changes_logged_) {
      spdlog::info("autopilot UDP address learnt from its frames (change {})", value);
      udp_peer_changes_logged_ = value;
    }
  }
}

}  // namespace meshsense::gateway
