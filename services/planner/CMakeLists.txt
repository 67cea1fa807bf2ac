meshsense_library(planner_core
  SOURCES planner_core.cc planner_scenario.cc search_priors.cc
  PUBLIC_DEPS meshsense::planning meshsense::models meshsense::util)

# The DDS inputs (validated, then handed to the core): shared by the node and the fuzz targets.
meshsense_library(planner_inputs
  SOURCES planner_inputs.cc
  PUBLIC_DEPS meshsense::planner_core meshsense::validate meshsense::service)

meshsense_executable(meshsense-planner
  SOURCES planner_main.cc planner_node.cc
  DEPS meshsense::planner_inputs meshsense::service)

meshsense_test(planner_core_test
  SOURCES test/planner_core_test.cc
  DEPS meshsense::planner_core
  LABELS unit)
