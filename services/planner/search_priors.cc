// The `search:` list of a planner section (docs/planner.md), apart from the epoch protocol so
// that PlannerCore itself needs no YAML.
#include "common/util/search_areas.h"
#include "services/planner/planner_core.h"

namespace meshsense::planner {

std::vector<PlannerConfig::SearchPrior> SearchPriorsFrom(const Config& c) {
  std::vector<PlannerConfig::SearchPrior> out;
  for (const SearchArea& a : ReadSearchAreas(c)) {
    PlannerConfig::SearchPrior sp;
    sp.emitter_id = a.emitter_id;
    sp.prior.sensor = planning::Sensor::kRssi;
    sp.prior.mean = planning::Vec4(a.x_m, a.y_m, a.kappa, a.alpha);
    sp.prior.cov =
        planning::Vec4(a.sigma_m * a.sigma_m, a.sigma_m * a.sigma_m, 1e-7, 2e-4).asDiagonal();
    out.push_back(sp);
  }
  return out;
}

}  // namespace meshsense::planner
