#pragma once
/// The `meshsense-lab eval-utility` document (docs/contracts.md): a planning scenario with every
/// vehicle's turn rates, and the answer (utility, per target, beta[vehicle][step]).
///
/// Input keys: "comm" ("perfect" | "direct" | "multihop", default "direct"), "base" [x, y, z]
/// (default [0, 0, 2]), "dt" [s] (1), "link" {"center", "width", "offset"} (the thesis fit) or
/// {"kind": "disc", "radius"} or {"kind": "perfect"}, "sigma_db" (2.9), "Q" [4 numbers, diagonal]
/// (the thesis tuning), "measurements_per_step" (1), "vehicles" [{"x", "y", "z", "psi" [rad],
/// "v0" [m/s], "omega_max" [rad/s], "turn_rates" [rad/s per step]}] in priority order, "targets"
/// [{"mean" [x, y, kappa, alpha], "cov" [16 numbers, row-major]}]; a target may say "sensor":
/// "bearing" (mean [x, y, vx, vy]), with "bearing_sigma_deg" (10) and the CV noise of
/// docs/models.md. The horizon T is the length of the turn-rate lists (all equal).

#include <string>

#include <nlohmann/json.hpp>

#include "common/planning/scenario.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

/// Parses the document into a scenario and plan; throws std::invalid_argument with one line
/// naming the offending key on anything malformed, non-finite or inconsistent (and on anything
/// Validate() rejects, e.g. a covariance that is not positive definite).
void ScenarioFromJson(const nlohmann::json& doc, Scenario* scenario, Plan* plan);

/// The answer: {"utility", "per_target", "beta": [vehicle][step], "hops": [vehicle][step],
/// "steps", "comm"}.
nlohmann::json UtilityToJson(const Scenario& s, const UtilityDetails& d);

/// Parses, evaluates and answers (throws std::invalid_argument like ScenarioFromJson).
nlohmann::json EvalUtilityJson(const nlohmann::json& doc);

}  // namespace meshsense::planning
