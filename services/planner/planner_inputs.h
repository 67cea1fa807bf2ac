#pragma once
// The planner's DDS inputs, free of DDS endpoints: every sample is validated
// (common/validate), counted and dropped when bad, converted and handed to PlannerCore. The node
// and the fuzz targets (tests/fuzz/targets/fuzz_plan.cc, ...) run the same code.

#include <cstdint>

#include "common/service/health.h"
#include "common/validate/validate.h"
#include "meshsense/msg/estimate.h"
#include "meshsense/msg/mesh.h"
#include "meshsense/msg/vehicle.h"
#include "services/planner/planner_core.h"

namespace meshsense::planner {

/// The Plan topic's sample <-> the core's record.
PlanRecord FromMsg(const msg::Plan& m);
msg::Plan ToMsg(const PlanRecord& p, uint32_t node, int64_t stamp_ns);

class PlannerInputs {
 public:
  PlannerInputs(PlannerCore& core, Health& health, validate::Limits limits, bool use_link_model)
      : core_(core), health_(health), limits_(std::move(limits)), use_link_model_(use_link_model) {}

  /// `now_ns`: the service clock (0 while it is not valid: stamps are not judged then).
  void OnVehicleState(const msg::VehicleState& m, int64_t now_ns);
  void OnPlan(const msg::Plan& m, int64_t now_ns);
  void OnEstimate(const msg::TargetEstimate& m, int64_t now_ns);
  void OnLinkModel(const msg::LinkModel& m, int64_t now_ns);

 private:
  template <class T>
  bool Admit(const T& m, int64_t now_ns);

  PlannerCore& core_;
  Health& health_;
  validate::Limits limits_;
  bool use_link_model_;
};

}  // namespace meshsense::planner
