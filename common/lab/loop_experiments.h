#pragma once
/// The closed-loop experiments of chapter 6 as configurations of RunClosedLoop: one aircraft near
/// the base, planned or flying an irregular waypoint pattern (6.1.1), and the four multi-aircraft
/// simulations of 6.3, planned with the link model (comm-aware) or with beta = 1 (sensing only).

#include <cstdint>
#include <string>
#include <vector>

#include "common/planning/closed_loop.h"

namespace meshsense::planning {

/// Ch. 6.1.1: one Tempest at 100 m starting 300 m from an emitter that stands within 50 m of the
/// base; the base's initial estimate is 100 m off in x and in y; 180 s. `planned`: receding-horizon
/// planning (direct link model); otherwise irregular waypoints drawn 50-450 m around the true
/// emitter (captured within 60 m, at most 90 s per leg), as the unplanned flights of the thesis.
/// The channel of a flight, not of chapter 3's simulations: 2.9 dB white noise plus correlated
/// log-normal shadowing of 4 dB with a 50 m decorrelation distance (set shadow_sigma_db = 0 for
/// docs/models.md's ideal Gaussian channel; docs/planning.md gives both results).
ClosedLoopConfig PlanningGainConfig(uint64_t seed, bool planned);

/// The scenarios of ch. 6.3.
const std::vector<std::string>& CommAwareScenarios();
/// Ch. 6.3 scenario by name (see CommAwareScenarios; throws std::invalid_argument otherwise):
/// aircraft start near the base, emitters far enough that a sensing aircraft cannot reach the base
/// directly; the network is multi-hop with the thesis's link fit. `comm_aware`: the planner uses
/// that link model; otherwise beta = 1 in planning (sensing only). 300 s.
ClosedLoopConfig CommAwareConfig(const std::string& scenario, uint64_t seed, bool comm_aware);

}  // namespace meshsense::planning
