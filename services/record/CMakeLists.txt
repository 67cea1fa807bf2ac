# meshsense-record / meshsense-replay (issue 13): DDS topics to and from MCAP files. The logic is a
# library (record_core, no DDS); the nodes wire it to raw DDS readers and writers.
meshsense_library(record_core
  SOURCES record_core.cc
  PUBLIC_DEPS meshsense::mcap)

meshsense_library(record_node
  SOURCES record_node.cc replay_node.cc
  PUBLIC_DEPS meshsense::record_core meshsense::service)

meshsense_executable(meshsense-record
  SOURCES record_main.cc
  DEPS meshsense::record_node)
meshsense_executable(meshsense-replay
  SOURCES replay_main.cc
  DEPS meshsense::record_node)

meshsense_test(record_test
  SOURCES test/record_core_test.cc
  DEPS meshsense::record_core
  LABELS unit)
