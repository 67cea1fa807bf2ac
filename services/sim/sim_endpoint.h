#pragma once
// meshsense-sim's per-aircraft endpoints, shared by sim_node.cc (the world's clock and topics)
// and sim_endpoints.cc (the autopilot links and receiver lines the gateways and ingests open).

#include <netinet/in.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "services/sim/sim_node.h"

namespace meshsense::sim {

/// Nobody reading a pty (a pty buffers ~20 kB even with no reader) shows as a queue that did
/// not shrink by a single byte over a whole check interval while it holds data. Then the backlog
/// is dropped, so that a reader that opens the line later starts with fresh lines, not minutes-
/// old ones. A reader that keeps up never loses anything.
struct Backlog {
  int queued = 0;
  uint64_t written = 0;  // bytes written since the last check
  /// True when it dropped a backlog.
  bool Check(int slave_fd) {
    int now = 0;
    if (ioctl(slave_fd, FIONREAD, &now) != 0) return false;
    const int64_t consumed = static_cast<int64_t>(queued) + static_cast<int64_t>(written) - now;
    written = 0;
    if (now > 0 && (consumed <= 0 || now >= 4000)) {  // 4095: the line discipline is full
      tcflush(slave_fd, TCIFLUSH);
      queued = 0;
      return true;
    }
    queued = now;
    return false;
  }
};

struct SimNode::Endpoint {
  size_t index = 0;
  const AircraftSpec* spec = nullptr;
  // Autopilot side.
  autopilot::Pty pty;  // serial
  int udp = -1;        // udp
  int udp_port = 0;
  sockaddr_in peer{};
  bool have_peer = false;
  int listen = -1, conn = -1;  // can
  std::unique_ptr<MavlinkAutopilotServer> mav;
  std::unique_ptr<CanAutopilotServer> canserver;
  std::string autopilot_path;
  // Receiver side.
  autopilot::Pty rx;
  std::string receiver_path;
  uint64_t rx_dropped = 0, ap_dropped = 0, connections = 0;
  Backlog rx_backlog, ap_backlog;

  int ap_fd() const {
    if (spec->autopilot == "serial") return pty.master;
    if (spec->autopilot == "udp") return udp;
    return conn;
  }
  ~Endpoint() {
    pty.Close();
    rx.Close();
    if (udp >= 0) ::close(udp);
    if (listen >= 0) ::close(listen);
    if (conn >= 0) ::close(conn);
  }
};

}  // namespace meshsense::sim
