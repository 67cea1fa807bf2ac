#pragma once
/// meshsense-gateway's wiring: Plan in, VehicleState out, the AutopilotLink on an I/O thread,
/// GatewayCore on the service loop (command and state timers in the service Clock's time).

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "common/autopilot/autopilot_link.h"
#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/service/service.h"
#include "common/util/log.h"
#include "services/gateway/gateway_core.h"

namespace meshsense::gateway {

/// Everything the `gateway:` section configures (docs/mavlink.md, docs/can.md).
struct GatewayConfig {
  GatewayParams params;
  double state_period_s = 0.1;
  std::string autopilot = "serial";  ///< serial | udp | can
  protocol::Geodetic origin = protocol::kDefaultOrigin;
  std::string serial_device = "/dev/ttyACM0";
  int serial_baud = 57600;
  std::string udp_local = "127.0.0.1:14540";
  std::string udp_remote;
  autopilot::MavlinkLinkOptions mavlink;
  std::string can_interface = "can0";
  std::string can_socket_path;  ///< non-empty: the simulator's seqpacket socket instead
  std::vector<autopilot::CanFilter> can_filters;

  /// Reads and validates the section (throws ConfigError naming the key).
  static GatewayConfig FromConfig(const Config& section, uint32_t node_id);
};

/// Builds the configured link (not yet connected).
std::unique_ptr<autopilot::AutopilotLink> MakeLink(const GatewayConfig& c);

class GatewayNode final : public Node {
 public:
  explicit GatewayNode(Service& s);
  ~GatewayNode() override;
  void Shutdown() override;

 private:
  void IoThread();
  void OnCommandTick();
  void Connect(bool reconnect);

  Service& s_;
  GatewayConfig config_;
  GatewayCore core_;
  dds::Reader<msg::Plan> plans_;
  dds::Writer<msg::VehicleState> states_;
  dds::Notifier notifier_;
  static constexpr size_t kMaxEarlyPlans = 16;
  std::vector<msg::Plan> early_plans_;  // arrived before the clock was valid (the newest 16)

  std::mutex link_mutex_;  // the link: I/O thread reads, loop thread writes and reconnects
  std::unique_ptr<autopilot::AutopilotLink> link_;
  uint64_t udp_rejected_logged_ = 0, udp_peer_changes_logged_ = 0;  // loop thread only
  LogLimiter udp_log_;
  int64_t last_connect_attempt_ns_ = 0;
  bool announced_connected_ = false;

  std::mutex queue_mutex_;
  std::vector<autopilot::ApEvent> queue_;
  bool link_broken_ = false;

  std::atomic<bool> stop_{false};
  std::thread io_;
};

}  // namespace meshsense::gateway
