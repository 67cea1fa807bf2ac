// Chapter 3 and 6 experiments (issue 4): utility-check, hierarchy, ordering, planning-gain,
// comm-aware, optimizers, eval-utility.
#include "lab.h"

namespace meshsense::lab {

void RegisterPlanningCommands(CLI::App&) {}

}  // namespace meshsense::lab
