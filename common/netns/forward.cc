#include "common/netns/forward.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace meshsense::netns {

namespace {

sockaddr_in Address(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  const std::string ip = host == "localhost" ? "127.0.0.1" : host;
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("'" + host + "' is not an IPv4 address");
  return a;
}

bool WriteAll(int fd, const char* p, ssize_t n) {
  while (n > 0) {
    const ssize_t w = send(fd, p, static_cast<size_t>(n), MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= w;
  }
  return true;
}

}  // namespace

TcpForward::TcpForward(const std::string& host, int port, int max_connections)
    : max_connections_(max_connections) {
  const sockaddr_in a = Address(host, port);
  listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  if (listen_fd_ < 0 || setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) != 0 ||
      bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0 ||
      listen(listen_fd_, 16) != 0) {
    const std::string why = std::strerror(errno);
    if (listen_fd_ >= 0) close(listen_fd_);
    throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port) + ": " + why);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
  if (pipe2(wake_, O_CLOEXEC) != 0) {
    close(listen_fd_);
    throw std::runtime_error("pipe2 failed");
  }
}

TcpForward::~TcpForward() {
  Stop();
  if (listen_fd_ >= 0) close(listen_fd_);
  for (int fd : wake_)
    if (fd >= 0) close(fd);
}

void TcpForward::Start(const std::string& netns_path, const std::string& target_host,
                       int target_port) {
  Address(target_host, target_port);  // validates
  int ns_fd = -1;
  if (!netns_path.empty()) {
    ns_fd = open(netns_path.c_str(), O_RDONLY | O_CLOEXEC);
    if (ns_fd < 0) throw std::runtime_error("cannot open network namespace " + netns_path);
  }
  accept_thread_ = std::thread(
      [this, ns_fd, target_host, target_port] { AcceptLoop(ns_fd, target_host, target_port); });
}

void TcpForward::Stop() {
  if (stop_.exchange(true)) return;
  if (wake_[1] >= 0) (void)!write(wake_[1], "x", 1);
  if (accept_thread_.joinable()) accept_thread_.join();
  // Wake every connection thread and wait for them (they hold `this`); bounded, though a
  // shut-down socket returns at once.
  std::unique_lock<std::mutex> lock(mutex_);
  for (int fd : open_fds_) shutdown(fd, SHUT_RDWR);
  idle_.wait_for(lock, std::chrono::seconds(5), [this] { return active_ == 0; });
}

void TcpForward::AcceptLoop(int ns_fd, std::string host, int port) {
  // This thread (and the connection threads it starts, which inherit its namespaces) lives in
  // the target namespace; the listening socket stays where it was made.
  if (ns_fd >= 0) {
    const bool entered = setns(ns_fd, CLONE_NEWNET) == 0;
    close(ns_fd);
    if (!entered) return;
  }
  while (!stop_.load()) {
    pollfd p[2] = {{listen_fd_, POLLIN, 0}, {wake_[0], POLLIN, 0}};
    if (poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (p[1].revents) return;
    if (!(p[0].revents & POLLIN)) continue;
    const int client = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (active_ >= max_connections_) {
        close(client);
        continue;
      }
      ++active_;
      open_fds_.insert(client);
    }
    ++connections_;
    std::thread([this, client, host, port] { Pipe(client, host, port); }).detach();
  }
}

void TcpForward::Pipe(int client, std::string host, int port) {
  const sockaddr_in a = Address(host, port);
  const int target = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (target >= 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    open_fds_.insert(target);
  }
  // Forward each chunk as it comes, without waiting for the peer's delayed ACK (Nagle).
  const int one = 1;
  setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  if (target >= 0) setsockopt(target, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  if (target >= 0 && !stop_.load() &&
      connect(target, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0) {
    char buf[16384];
    bool open = true;
    while (open && !stop_.load()) {
      pollfd p[2] = {{client, POLLIN, 0}, {target, POLLIN, 0}};
      if (poll(p, 2, -1) < 0) {
        if (errno == EINTR) continue;
        break;
      }
      for (int i = 0; i < 2 && open; ++i) {
        if (!(p[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const ssize_t n = recv(p[i].fd, buf, sizeof(buf), 0);
        open = n > 0 && WriteAll(p[1 - i].fd, buf, n);
      }
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (int fd : {client, target}) {
    if (fd < 0) continue;
    open_fds_.erase(fd);
    close(fd);
  }
  --active_;
  idle_.notify_all();
}

}  // namespace meshsense::netns
