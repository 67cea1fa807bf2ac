// The `search:` list of a planner section (docs/planner.md), apart from the epoch protocol so
// that PlannerCore itself needs no YAML.
#include "services/planner/planner_core.h"

namespace meshsense::planner {

std::vector<PlannerConfig::SearchPrior> SearchPriorsFrom(const Config& c) {
  std::vector<PlannerConfig::SearchPrior> out;
  for (const Config& t : c.Sections("search")) {
    PlannerConfig::SearchPrior sp;
    sp.emitter_id = t.Require<uint32_t>("emitter_id");
    const double sigma = t.GetInRange<double>("sigma_m", 300.0, 1.0, 1e5);
    sp.prior.sensor = planning::Sensor::kRssi;
    sp.prior.mean = planning::Vec4(t.Require<double>("x_m"), t.Require<double>("y_m"),
                                   t.GetInRange<double>("kappa", 11.5, -200.0, 200.0),
                                   t.GetInRange<double>("alpha", 3.5, 0.5, 10.0));
    sp.prior.cov = planning::Vec4(sigma * sigma, sigma * sigma, 1e-7, 2e-4).asDiagonal();
    out.push_back(sp);
  }
  return out;
}

}  // namespace meshsense::planner
