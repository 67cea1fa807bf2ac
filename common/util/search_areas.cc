#include "common/util/search_areas.h"

#include <set>

namespace meshsense {

std::vector<SearchArea> ReadSearchAreas(const Config& section) {
  std::vector<SearchArea> out;
  std::set<uint32_t> seen;
  for (const Config& t : section.Sections("search")) {
    SearchArea a;
    a.emitter_id = t.Require<uint32_t>("emitter_id");
    a.x_m = t.Require<double>("x_m");
    a.y_m = t.Require<double>("y_m");
    a.sigma_m = t.GetInRange<double>("sigma_m", a.sigma_m, 1.0, 1e5);
    a.kappa = t.GetInRange<double>("kappa", a.kappa, -200.0, 200.0);
    a.alpha = t.GetInRange<double>("alpha", a.alpha, 0.5, 10.0);
    if (!seen.insert(a.emitter_id).second) t.Fail("emitter_id", "listed twice");
    out.push_back(a);
  }
  return out;
}

}  // namespace meshsense
