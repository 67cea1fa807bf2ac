meshsense_library(dds
  SOURCES participant.cc loop.cc sim_clock.cc raw.cc
  PUBLIC_DEPS meshsense::msg meshsense::idl_text meshsense::util fastrtps)
target_compile_definitions(meshsense_dds PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

meshsense_test(dds_test
  SOURCES test/qos_profile_test.cc test/loop_test.cc
  DEPS meshsense::dds
  LABELS unit)
target_compile_definitions(dds_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

meshsense_test(discovery_server_test
  SOURCES test/discovery_server_test.cc
  DEPS meshsense::dds
  LABELS integration)
target_compile_definitions(discovery_server_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
