# Planning core (issue 4): the communication-aware information utility (modified and full mutual
# information), the GA, the hierarchical / centralised planners and the receding-horizon loop.
# Pure C++ and Eigen: no DDS, no I/O.
meshsense_library(planning
  SOURCES scenario.cc utility.cc full_mi.cc ga.cc planner.cc
  PUBLIC_DEPS meshsense::models Eigen3::Eigen)

meshsense_test(planning_test
  SOURCES test/utility_test.cc test/full_mi_test.cc test/ga_test.cc test/planner_test.cc
  DEPS meshsense::planning
  LABELS unit)
