# DDS interoperability with an outside implementation: Eclipse Cyclone DDS (Debian's cyclonedds-dev
# and cyclonedds-tools), its C types generated from our idl/ by Cyclone's own idlc. Built only when
# Cyclone is found (tests/CMakeLists.txt); ./deploy/test installs it (deploy/lib.sh).
idlc_generate(TARGET meshsense_cyclone_msg
  FILES
    ${PROJECT_SOURCE_DIR}/idl/types.idl
    ${PROJECT_SOURCE_DIR}/idl/vehicle.idl
    ${PROJECT_SOURCE_DIR}/idl/measurement.idl
    ${PROJECT_SOURCE_DIR}/idl/estimate.idl
    ${PROJECT_SOURCE_DIR}/idl/mesh.idl
    ${PROJECT_SOURCE_DIR}/idl/health.idl
  INCLUDES ${PROJECT_SOURCE_DIR}/idl)

add_executable(meshsense-cyclone-peer cyclone_peer.c)
target_compile_options(meshsense-cyclone-peer PRIVATE -Wall -Wextra)
target_link_libraries(meshsense-cyclone-peer PRIVATE meshsense_cyclone_msg CycloneDDS::ddsc)
set_target_properties(meshsense-cyclone-peer PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${MESHSENSE_BIN_DIR}
  C_STANDARD 11
  C_EXTENSIONS ON)

meshsense_test(dds_interop_test
  SOURCES dds_interop_test.cc
  DEPS meshsense::test_support
  LABELS interop TIMEOUT 120)
target_compile_definitions(dds_interop_test PRIVATE
  MESHSENSE_CYCLONE_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/loopback.xml")
add_subdirectory(appendable)
add_dependencies(dds_interop_test
  meshsense-cyclone-peer meshsense-cyclone-peer-appendable meshsense-topic-probe)

# The Cyclone participant, configured by loopback.xml next to a veth interface, sends nothing off
# loopback (the same check as network.default_profile_stays_on_loopback for our own profile).
add_test(NAME interop.cyclone_stays_on_loopback
  COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/loopback_only_test.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/exchange.sh)
set_tests_properties(interop.cyclone_stays_on_loopback PROPERTIES
  LABELS interop TIMEOUT 120
  ENVIRONMENT "MESHSENSE_BIN_DIR=${MESHSENSE_BIN_DIR};MESHSENSE_LOOPBACK_ANY_BIND=1")
