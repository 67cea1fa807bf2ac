# meshsense-linkmon: the DDS-free inputs (linkmon_core, also driven by the fuzz targets) and the node.
meshsense_library(linkmon_core
  SOURCES linkmon_core.cc
  PUBLIC_DEPS meshsense::mesh meshsense::validate meshsense::service)

meshsense_executable(meshsense-linkmon
  SOURCES linkmon_main.cc linkmon_node.cc
  DEPS meshsense::linkmon_core meshsense::service meshsense::mesh)

meshsense_test(linkmon_test
  SOURCES test/linkmon_core_test.cc
  DEPS meshsense::linkmon_core
  LABELS unit)
