meshsense_library(planner_core
  SOURCES planner_core.cc
  PUBLIC_DEPS meshsense::planning meshsense::models meshsense::util)

meshsense_executable(meshsense-planner
  SOURCES planner_main.cc planner_node.cc
  DEPS meshsense::planner_core meshsense::service)

meshsense_test(planner_core_test
  SOURCES test/planner_core_test.cc
  DEPS meshsense::planner_core
  LABELS unit)
