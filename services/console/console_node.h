#pragma once
// meshsense-console: subscribes to the mission's topics on the ground station, keeps the page's
// state (console_core.h) on the service loop, and serves the page, its assets and a stream of
// snapshots (server-sent events) over HTTP (cpp-httplib) on the configured address
// (docs/console.md).

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/dds/endpoint.h"
#include "common/service/service.h"
#include "common/util/clock.h"
#include "services/console/console_core.h"

namespace httplib {
class Server;
}

namespace meshsense::console {

/// The newest snapshot, handed from the loop thread to the HTTP threads.
class FrameHub {
 public:
  void Publish(std::string frame);
  /// Waits until a frame newer than `*seq` exists (true, *seq and *frame updated), the hub stops
  /// or `timeout_s` passes (false).
  bool Wait(uint64_t* seq, std::shared_ptr<const std::string>* frame, double timeout_s);
  std::shared_ptr<const std::string> Latest() const;
  void Stop();
  bool stopped() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const std::string> frame_;
  uint64_t seq_ = 0;
  bool stopped_ = false;
};

class ConsoleNode final : public Node {
 public:
  explicit ConsoleNode(Service& s);
  ~ConsoleNode() override;
  void Shutdown() override;

 private:
  template <class T>
  void Subscribe(dds::Reader<T>& reader, bool (ConsoleState::*on)(const T&, int64_t),
                 const char* kind);
  void PublishFrame();
  void Routes();

  Service& s_;
  ListenAddress listen_;
  size_t max_clients_ = 16;
  std::unique_ptr<ConsoleState> state_;
  SystemClock wall_;
  FrameHub hub_;
  std::unique_ptr<httplib::Server> http_;
  std::thread http_thread_;
  std::atomic<int> clients_{0};

  dds::Reader<msg::VehicleState> vehicles_;
  dds::Reader<msg::Plan> plans_;
  dds::Reader<msg::TargetEstimate> estimates_;
  dds::Reader<msg::LinkStatus> links_;
  dds::Reader<msg::LinkModel> models_;
  dds::Reader<msg::Heartbeat> heartbeats_;
  dds::Reader<msg::ServiceHealth> health_;
  dds::Reader<msg::DeliveryReport> delivery_;
};

}  // namespace meshsense::console
