#pragma once
// meshsense-planner: wires PlannerCore to the topics (one planner per aircraft).

#include <atomic>
#include <memory>
#include <optional>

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
  /// Writes the current plan again every plan_repeat_s of clock time until it ends: over a lossy
  /// mesh each copy is another chance for the aircraft after this one (docs/planner.md).
  void Repeat();
  Service& s_;
  PlannerCore core_;
  std::unique_ptr<PlannerInputs> inputs_;
  double budget_clock_s_;
  double plan_repeat_s_ = 0.05;
  std::optional<msg::Plan> last_plan_;
  int64_t last_plan_end_ns_ = 0;
  int64_t last_write_ns_ = 0;
  std::atomic<int64_t> newest_estimate_ns_{0};  // written on the loop, read by the health gauge
  std::string last_role_;
  planning::GaOptions ga_;
  dds::Reader<msg::VehicleState> states_;
  dds::Reader<msg::Plan> plans_in_;
  dds::Reader<msg::TargetEstimate> estimates_;
  dds::Reader<msg::LinkModel> links_;
  dds::Writer<msg::Plan> plans_out_;
};

}  // namespace meshsense::planner
