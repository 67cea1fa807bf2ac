#pragma once
/// The planners' and experiments' random numbers: the project's one generator
/// (common/util/rng.h).

#include "common/util/rng.h"

namespace meshsense::planning {

using ::meshsense::Rng;

}  // namespace meshsense::planning
