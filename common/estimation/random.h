#pragma once
/// The estimation code's random numbers: the project's one generator (common/util/rng.h).

#include "common/util/rng.h"

namespace meshsense::estimation {

using ::meshsense::DeriveSeed;
using ::meshsense::Rng;
using ::meshsense::SplitMix64;

}  // namespace meshsense::estimation
