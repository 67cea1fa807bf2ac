#include "services/sim/sim_endpoint.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "common/models/link.h"
#include "common/util/address.h"
#include "common/util/thread.h"
namespace meshsense::sim {

namespace can = protocol::can;
using nlohmann::json;

void SimNode::SetUpEndpoint(Endpoint& e) {
  const AircraftSpec& a = *e.spec;
  const std::string prefix = run_dir_ + "/aircraft-" + std::to_string(a.id);
  std::string err;
  auto& ap = world_->autopilot(e.index);
  if (a.autopilot == "can") {
    e.canserver = std::make_unique<CanAutopilotServer>(ap, frame_, static_cast<uint8_t>(a.id),
                                                       world_->start_ns());
    e.autopilot_path = prefix + "-autopilot";
    e.listen = autopilot::ListenSeqpacket(e.autopilot_path, &err);
    if (e.listen < 0) throw std::runtime_error("aircraft " + std::to_string(a.id) + ": " + err);
  } else {
    e.mav = std::make_unique<MavlinkAutopilotServer>(ap, frame_, static_cast<uint8_t>(a.id),
                                                     world_->start_ns());
    if (a.autopilot == "serial") {
      if (!autopilot::OpenPty(&e.pty, &err) ||
          !autopilot::ReplaceSymlink(e.pty.slave_path, prefix + "-autopilot", &err))
        throw std::runtime_error("aircraft " + std::to_string(a.id) + ": " + err);
      e.autopilot_path = prefix + "-autopilot";
    } else {
      e.udp =
          autopilot::BindUdp(flags_.udp_host + ":" + std::to_string(a.udp_port), &e.udp_port, &err);
      if (e.udp < 0) throw std::runtime_error("aircraft " + std::to_string(a.id) + ": " + err);
      e.autopilot_path = flags_.udp_host + ":" + std::to_string(e.udp_port);
      std::ofstream(prefix + "-autopilot.udp") << e.autopilot_path << "\n";
    }
  }
  if (!autopilot::OpenPty(&e.rx, &err) ||
      !autopilot::ReplaceSymlink(e.rx.slave_path, prefix + "-receiver", &err))
    throw std::runtime_error("aircraft " + std::to_string(a.id) + " receiver: " + err);
  e.receiver_path = prefix + "-receiver";
}

void SimNode::WriteEndpoints() {
  json j = {{"run_dir", run_dir_}, {"truth_log", truth_path_}, {"pid", getpid()}};
  for (const auto& e : endpoints_) {
    json a = {{"id", e->spec->id},
              {"autopilot", e->spec->autopilot},
              {"autopilot_path", e->autopilot_path},
              {"receiver_path", e->receiver_path},
              {"receiver_device", e->rx.slave_path}};
    // The gateway: section that drives this aircraft (merge it into the gateway's config).
    json g = {{"vehicle_id", e->spec->id},
              {"airframe", e->spec->airframe.name},
              {"autopilot", e->spec->autopilot},
              {"origin",
               {{"lat_deg", scenario_.origin.lat_deg},
                {"lon_deg", scenario_.origin.lon_deg},
                {"alt_m", scenario_.origin.alt_m}}}};
    if (e->spec->autopilot == "serial") {
      a["autopilot_device"] = e->pty.slave_path;
      g["serial"] = {{"device", e->autopilot_path}};
    } else if (e->spec->autopilot == "udp") {
      a["udp_port"] = e->udp_port;
      g["udp"] = {{"local", flags_.udp_host == "127.0.0.1" ? "127.0.0.1:0" : "0.0.0.0:0"},
                  {"remote", e->autopilot_path}};
    } else {
      g["can"] = {{"socket_path", e->autopilot_path}};
    }
    a["gateway"] = g;
    j["aircraft"].push_back(a);
  }
  const std::string tmp = run_dir_ + "/endpoints.json.tmp";
  std::ofstream(tmp) << j.dump(2) << "\n";
  std::filesystem::rename(tmp, run_dir_ + "/endpoints.json");
}

void SimNode::SendBytes(Endpoint& e, const std::vector<uint8_t>& bytes) {
  if (bytes.empty()) return;
  if (e.spec->autopilot == "serial") {
    const ssize_t w = ::write(e.pty.master, bytes.data(), bytes.size());
    if (w > 0) e.ap_backlog.written += static_cast<uint64_t>(w);
    if (w != static_cast<ssize_t>(bytes.size())) {
      tcflush(e.pty.slave, TCIFLUSH);  // no gateway reading: drop the stale backlog
      ++e.ap_dropped;
      s_.health().Counter("telemetry_dropped")++;
    }
  } else if (e.have_peer) {
    const ssize_t w = ::sendto(e.udp, bytes.data(), bytes.size(), 0,
                               reinterpret_cast<const sockaddr*>(&e.peer), sizeof e.peer);
    if (w != static_cast<ssize_t>(bytes.size())) s_.health().Counter("telemetry_dropped")++;
  }
}

void SimNode::SendFrames(Endpoint& e, const std::vector<can::CanFrame>& frames) {
  if (e.conn < 0) return;
  for (const auto& f : frames) {
    if (!autopilot::WriteCanFrame(e.conn, f)) {
      s_.health().Counter("telemetry_dropped")++;
      break;
    }
  }
}

void SimNode::ReadAutopilot(Endpoint& e) {
  const int64_t now = world_->now_ns();
  if (e.spec->autopilot == "can") {
    std::vector<can::CanFrame> replies;
    for (int i = 0; i < 256; ++i) {
      can::CanFrame f;
      const int r = autopilot::ReadCanFrame(e.conn, &f);
      if (r == 0) break;
      if (r == -1) {
        ::close(e.conn);
        e.conn = -1;
        spdlog::info("aircraft {}: gateway disconnected from the CAN socket", e.spec->id);
        break;
      }
      if (r == -2) continue;  // malformed packet
      e.canserver->OnFrame(f, now, &replies);
    }
    SendFrames(e, replies);
    return;
  }
  uint8_t buf[4096];
  std::vector<uint8_t> replies;
  for (int i = 0; i < 64; ++i) {
    ssize_t n;
    if (e.spec->autopilot == "serial") {
      n = ::read(e.pty.master, buf, sizeof buf);
    } else {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      n = ::recvfrom(e.udp, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n > 0) {
        if (!e.have_peer || from.sin_port != e.peer.sin_port ||
            from.sin_addr.s_addr != e.peer.sin_addr.s_addr) {
          e.peer = from;
          e.have_peer = true;
          e.mav->Reset();
          s_.health().Counter("gateway_connections")++;
          spdlog::info("aircraft {}: gateway at udp {}:{}", e.spec->id, inet_ntoa(from.sin_addr),
                       ntohs(from.sin_port));
        }
      }
    }
    if (n <= 0) break;
    e.mav->Feed(buf, static_cast<size_t>(n), now, &replies);
  }
  SendBytes(e, replies);
}

void SimNode::Poll(int64_t timeout_ns) {
  std::vector<pollfd> fds;
  std::vector<std::pair<Endpoint*, bool>> who;  // (endpoint, is listener)
  for (auto& e : endpoints_) {
    if (e->listen >= 0) {
      fds.push_back({e->listen, POLLIN, 0});
      who.emplace_back(e.get(), true);
    }
    const int fd = e->ap_fd();
    if (fd >= 0) {
      fds.push_back({fd, POLLIN, 0});
      who.emplace_back(e.get(), false);
    }
  }
  timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000),
              static_cast<long>(timeout_ns % 1'000'000'000)};
  const int n = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
  if (n <= 0) return;
  for (size_t k = 0; k < fds.size(); ++k) {
    if (!(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    Endpoint& e = *who[k].first;
    if (who[k].second) {
      const int c = ::accept4(e.listen, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c >= 0) {
        if (e.conn >= 0) ::close(e.conn);
        e.conn = c;
        e.canserver->Reset();
        s_.health().Counter("gateway_connections")++;
        spdlog::info("aircraft {}: gateway connected to the CAN socket", e.spec->id);
      }
    } else {
      ReadAutopilot(e);
    }
  }
}

}  // namespace meshsense::sim
