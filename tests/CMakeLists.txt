# Integration (several real processes) and soak tests; unit tests live beside the code.
# Every test binary links test_temp (meshsense_test): temporary directories removed once the tests
# passed.
meshsense_library(test_temp
  SOURCES support/temp_dir.cc
  PUBLIC_DEPS GTest::gtest)
meshsense_library(test_support
  SOURCES support/process.cc
  PUBLIC_DEPS Threads::Threads meshsense::service meshsense::process meshsense::test_temp)
target_compile_definitions(meshsense_test_support PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The probe temp_dir_test runs (a test binary of its own, not registered with CTest).
add_executable(temp_dir_probe support/test/temp_dir_probe.cc)
target_compile_options(temp_dir_probe PRIVATE ${MESHSENSE_WARNINGS})
target_link_libraries(temp_dir_probe PRIVATE meshsense_test_temp GTest::gtest GTest::gtest_main)
set_target_properties(temp_dir_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${MESHSENSE_TEST_BIN_DIR})
meshsense_test(temp_dir_test
  SOURCES support/test/temp_dir_test.cc
  DEPS meshsense::test_support)
target_compile_definitions(temp_dir_test PRIVATE TEMP_DIR_PROBE="$<TARGET_FILE:temp_dir_probe>")
add_dependencies(temp_dir_test temp_dir_probe)
add_subdirectory(integration)
add_subdirectory(fuzz)
add_subdirectory(soak)

# DDS interop against Eclipse Cyclone DDS: only where Cyclone (cyclonedds-dev, cyclonedds-tools)
# is installed; ./deploy/test installs both.
find_package(CycloneDDS QUIET)
if(CycloneDDS_FOUND)
  add_subdirectory(interop/cyclone)
else()
  message(STATUS "Cyclone DDS not found: the DDS interop tests (label interop) are not built")
endif()
