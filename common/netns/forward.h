#pragma once
/// A TCP forwarder from one network namespace into another, on this machine only: it listens on
/// an address of the namespace it is created in (e.g. the host's loopback) and connects each
/// accepted connection to an address inside another namespace (e.g. 127.0.0.1 of the ground
/// station's namespace in a simulated mission), copying bytes both ways. A socket belongs to the
/// namespace it was created in, so the listening socket is made here and the forwarding thread
/// enters the target namespace before it connects anywhere.

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>
#include <string>
#include <thread>

namespace meshsense::netns {

class TcpForward {
 public:
  /// Listens on host:port (an IPv4 literal or "localhost") in the calling thread's network
  /// namespace. Throws std::runtime_error when it cannot (address in use, ...).
  TcpForward(const std::string& host, int port, int max_connections = 32);
  ~TcpForward();  ///< stops forwarding and closes every connection
  TcpForward(const TcpForward&) = delete;
  TcpForward& operator=(const TcpForward&) = delete;

  /// Starts forwarding to target_host:target_port inside the network namespace `netns_path`
  /// (/run/netns/NAME; empty: the caller's own). Throws if the namespace cannot be opened.
  void Start(const std::string& netns_path, const std::string& target_host, int target_port);
  void Stop();
  int port() const { return port_; }
  uint64_t connections() const { return connections_.load(); }

 private:
  void AcceptLoop(int ns_fd, std::string host, int port);
  void Pipe(int client, std::string host, int port);

  int listen_fd_ = -1;
  int wake_[2] = {-1, -1};
  int port_ = 0;
  int max_connections_;
  std::thread accept_thread_;
  std::mutex mutex_;
  std::condition_variable idle_;
  std::set<int> open_fds_;
  int active_ = 0;  // connection threads running (detached; Stop waits for them), under mutex_
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> connections_{0};
};

}  // namespace meshsense::netns
