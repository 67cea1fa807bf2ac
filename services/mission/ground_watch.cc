#include "ground_watch.h"

#include <exception>
#include <stdexcept>
#include <thread>

#include "common/netns/command.h"
#include "common/util/clock.h"

namespace meshsense::mission {

GroundWatch::GroundWatch(const dds::DdsOptions& o, const std::string& netns_path) {
  // Network namespaces belong to threads: the participant is made on a thread of its own that
  // enters the ground's namespace first, so its sockets and the threads Fast DDS starts for it
  // (receive, events) live there, while the launcher's threads stay where they are.
  std::exception_ptr failure;
  std::thread maker([&] {
    try {
      netns::EnterNetworkNamespace(netns_path, "the ground's namespace");
      participant_ = std::make_unique<dds::Participant>(o);
      health_ = std::make_unique<dds::Reader<msg::ServiceHealth>>(*participant_);
      health_->SetListener([this](dds::Reader<msg::ServiceHealth>& r) {
        msg::ServiceHealth h;
        while (r.Take(h)) {
          std::lock_guard<std::mutex> lock(mutex_);
          instances_[{h.node_id(), std::string(h.service().c_str())}].Update(
              h.pid(), h.uptime_s(), static_cast<double>(SteadyNowNs()) * 1e-9);
        }
      });
    } catch (...) {
      failure = std::current_exception();
    }
  });
  maker.join();
  if (failure) {
    health_.reset();
    participant_.reset();
    std::rethrow_exception(failure);
  }
}

GroundWatch::~GroundWatch() {
  if (health_) health_->SetListener(nullptr);
  health_.reset();
  participant_.reset();
}

uint32_t GroundWatch::Instances(uint32_t node, const std::string& service) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = instances_.find({node, service});
  return it == instances_.end() ? 0 : it->second.count;
}

}  // namespace meshsense::mission
