#pragma once
/// The mission's search areas: the `search:` list of the planner, fusion and console sections
/// (docs/planner.md; docs/estimation.md, "Search areas"), where the team was told to look for each
/// expected emitter. One reader of its keys for every service that takes it.

#include <cstdint>
#include <vector>

#include "common/util/config.h"

namespace meshsense {

struct SearchArea {
  uint32_t emitter_id = 0;
  double x_m = 0, y_m = 0;
  double sigma_m = 300.0;            ///< isotropic position standard deviation
  double kappa = 11.5, alpha = 3.5;  ///< prior means of the radio parameters (the planner's)
};

/// Every entry of `search:` (none: empty). Fails (ConfigError naming the key) on a missing or
/// out-of-range key, or an emitter listed twice.
std::vector<SearchArea> ReadSearchAreas(const Config& section);

}  // namespace meshsense
