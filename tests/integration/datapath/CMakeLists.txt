# datapath integration tests (issue 5): real meshsense-ingest and meshsense-fusion processes.
# The harness is a library: the record/replay tests (tests/integration/record) drive it too.
meshsense_library(datapath_harness
  SOURCES datapath_harness.cc
  PUBLIC_DEPS meshsense::test_support meshsense::dds meshsense::io meshsense::receiver
              meshsense::models)
meshsense_test(datapath_integration_test
  SOURCES datapath_test.cc
  DEPS meshsense::datapath_harness
  LABELS integration TIMEOUT 180)
add_dependencies(datapath_integration_test meshsense-ingest meshsense-fusion)
