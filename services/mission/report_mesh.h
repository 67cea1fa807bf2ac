#pragma once
// The emulated mesh's part of report.json (docs/mission.md "Report"), for BuildReport.

#include <nlohmann/json.hpp>

#include "report.h"

namespace meshsense::mission {

// The emulated mesh, hop by hop (docs/mission.md): each drops-log entry holds the state from its
// time on (per aircraft the route to the base, its hops and truth delivery; every link's beta) and
// what crossed the mesh since the previous entry, which happened under that previous entry's
// state. Adds per-vehicle relay_hops and route_delivery, and the top-level links, routes and
// mesh_routing.
void MeshReport(const ReportInput& in, nlohmann::json* r);

}  // namespace meshsense::mission
