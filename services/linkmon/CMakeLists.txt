meshsense_executable(meshsense-linkmon
  SOURCES linkmon_main.cc linkmon_node.cc
  DEPS meshsense::service meshsense::mesh)
