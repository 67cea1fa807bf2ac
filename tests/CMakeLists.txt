# Integration (several real processes) and soak tests; unit tests live beside the code.
meshsense_library(test_support
  SOURCES support/process.cc
  PUBLIC_DEPS Threads::Threads meshsense::service meshsense::process)
target_compile_definitions(meshsense_test_support PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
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
