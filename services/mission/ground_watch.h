#pragma once
// A second observer of a simulated mission, on the ground station's node (docs/mission.md "Soak
// faults"). The launcher's own observer sits in the simulator's namespace, whose links the mesh
// never drops: with unicast peers a restarted aircraft service announces itself to it straight
// away, whatever the radio carries. The ground watch hears the service only as the ground
// station's own services do, over the emulated mesh and through whatever discovery the mission
// uses, so a kill's recovery is measured where it matters, at the fusion center.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "common/dds/endpoint.h"
#include "observer.h"

namespace meshsense::mission {

class GroundWatch {
 public:
  /// Creates a participant with options `o` inside the network namespace `netns_path`
  /// (/run/netns/...) and reads ServiceHealth there. Throws std::runtime_error if the namespace
  /// cannot be entered or the participant not made.
  GroundWatch(const dds::DdsOptions& o, const std::string& netns_path);
  ~GroundWatch();
  GroundWatch(const GroundWatch&) = delete;
  GroundWatch& operator=(const GroundWatch&) = delete;

  /// How many process instances of the service the ground has heard so far.
  uint32_t Instances(uint32_t node, const std::string& service) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<uint32_t, std::string>, InstanceCount> instances_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::ServiceHealth>> health_;
};

}  // namespace meshsense::mission
