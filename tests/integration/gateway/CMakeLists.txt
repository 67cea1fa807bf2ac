# Gateway and simulator integration tests: MAVLink interop against node-mavlink, real sim and
# gateway processes in closed loop.
meshsense_test(mavlink_interop_test
  SOURCES mavlink_interop_test.cc
  DEPS meshsense::test_support meshsense::protocol nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 120)

meshsense_library(gateway_test_harness
  SOURCES sim_harness.cc
  PUBLIC_DEPS meshsense::test_support meshsense::dds nlohmann_json::nlohmann_json Eigen3::Eigen)
meshsense_test(sim_closed_loop_test
  SOURCES sim_closed_loop_test.cc
  DEPS meshsense::gateway_test_harness
  LABELS integration TIMEOUT 180)
# The processes under test must be built first.
add_dependencies(sim_closed_loop_test meshsense-sim meshsense-gateway)
meshsense_test(gateway_failsafe_integration_test
  SOURCES gateway_failsafe_integration_test.cc
  DEPS meshsense::gateway_test_harness meshsense::autopilot
  LABELS integration TIMEOUT 120)
add_dependencies(gateway_failsafe_integration_test meshsense-gateway)
