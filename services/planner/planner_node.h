#pragma once
// meshsense-planner: wires PlannerCore to the topics (one planner per aircraft).

#include <memory>
#include "common/dds/endpoint.h"
#include "common/service/service.h"

#include "planner_core.h"
#include "planner_inputs.h"

namespace meshsense::planner {

/// Reads the `planner:` section (every key has a default).
PlannerConfig ConfigFrom(const Config& c, uint32_t node_id);

class PlannerNode final : public Node {
 public:
  explicit PlannerNode(Service& s);

 private:
  void Tick();
  Service& s_;
  PlannerCore core_;
  std::unique_ptr<PlannerInputs> inputs_;
  double budget_clock_s_;
  planning::GaOptions ga_;
  dds::Reader<msg::VehicleState> states_;
  dds::Reader<msg::Plan> plans_in_;
  dds::Reader<msg::TargetEstimate> estimates_;
  dds::Reader<msg::LinkModel> links_;
  dds::Writer<msg::Plan> plans_out_;
};

}  // namespace meshsense::planner
