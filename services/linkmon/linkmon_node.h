#pragma once
// meshsense-linkmon: heartbeats at a fixed rate, per-link delivery from sequence gaps, and on the
// ground station the online fit of the link model that planners use.

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "common/dds/endpoint.h"
#include "common/mesh/delivery.h"
#include "common/mesh/link_fit.h"
#include "common/service/service.h"
#include "services/linkmon/linkmon_core.h"

namespace meshsense::linkmon {

class LinkmonNode final : public Node {
 public:
  explicit LinkmonNode(Service& s);

 private:
  void SendHeartbeat();
  void PublishStatus();
  void Fit();
  void PollBatman();

  Service& s_;
  double period_s_, window_s_;
  bool fit_enabled_;
  uint64_t fit_min_;
  std::string batctl_, batman_if_;
  std::map<std::string, uint32_t> batman_macs_;
  std::map<uint32_t, double> batman_tq_;
  uint32_t seq_ = 0;
  std::unique_ptr<LinkmonCore> core_;
  mesh::LinkPrior prior_;

  dds::Writer<msg::Heartbeat> heartbeat_writer_;
  dds::Reader<msg::Heartbeat> heartbeat_reader_;
  dds::Reader<msg::VehicleState> state_reader_;
  dds::Writer<msg::LinkStatus> status_writer_;
  std::unique_ptr<dds::Writer<msg::LinkModel>> model_writer_;
};

}  // namespace meshsense::linkmon
