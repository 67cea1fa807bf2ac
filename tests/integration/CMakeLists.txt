meshsense_executable(meshsense-topic-probe
  SOURCES topic_probe.cc
  DEPS meshsense::dds CLI11::CLI11
  TEST_TOOL)
meshsense_executable(meshsense-probe
  SOURCES probe_service.cc
  DEPS meshsense::service
  TEST_TOOL)

meshsense_test(foundation_integration_test
  SOURCES foundation_test.cc
  DEPS meshsense::test_support meshsense::dds
  LABELS integration TIMEOUT 300)

add_test(NAME network.default_profile_stays_on_loopback
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loopback_only_test.sh)
set_tests_properties(network.default_profile_stays_on_loopback PROPERTIES
  LABELS integration TIMEOUT 180
  ENVIRONMENT "MESHSENSE_BIN_DIR=${MESHSENSE_BIN_DIR}")
add_subdirectory(datapath)
add_subdirectory(gateway)
add_subdirectory(mission)
add_subdirectory(console)
add_subdirectory(record)
add_subdirectory(security)
