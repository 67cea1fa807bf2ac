# meshsense-sim: the simulated world. The physics (EmulatedAutopilot, World) and the protocol far
# ends are pure and unit-tested; sim_node.cc is the process around them.
meshsense_library(sim_core
  SOURCES emulated_autopilot.cc scenario.cc world.cc autopilot_server.cc
  PUBLIC_DEPS meshsense::models meshsense::protocol meshsense::util)
meshsense_executable(meshsense-sim
  SOURCES sim_main.cc sim_node.cc sim_endpoints.cc
  DEPS meshsense::sim_core meshsense::autopilot meshsense::service nlohmann_json::nlohmann_json)

meshsense_test(autopilot_failsafe_test
  SOURCES test/autopilot_failsafe_test.cc
  DEPS meshsense::sim_core
  LABELS unit)
meshsense_test(sim_world_test
  SOURCES test/sim_world_test.cc
  DEPS meshsense::sim_core meshsense::autopilot
  LABELS unit)
target_compile_definitions(sim_world_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
