// Optimiser comparison (issue 4): our GA against pagmo's algorithms on the planning utility.
#include "lab.h"

namespace meshsense::lab {

void RegisterPlanningOptimizerCommands(CLI::App&) {}

}  // namespace meshsense::lab
