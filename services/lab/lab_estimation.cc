// Chapter 5 experiments (issue 3): filters.
#include "lab.h"

namespace meshsense::lab {

void RegisterEstimationCommands(CLI::App&) {}

}  // namespace meshsense::lab
