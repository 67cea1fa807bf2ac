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

# Identity bound to payload (issue 12): aircraft 2 speaking for aircraft 1 on every per-vehicle
# topic, without security (partitions alone) and with the mission PKI.
meshsense_test(identity_integration_test
  SOURCES identity_test.cc datapath_harness.cc
  DEPS meshsense::test_support meshsense::dds meshsense::io meshsense::receiver meshsense::models
  LABELS integration TIMEOUT 120)
add_dependencies(identity_integration_test meshsense-ingest meshsense-fusion meshsense-planner)
meshsense_test(identity_security_test
  SOURCES identity_test.cc datapath_harness.cc
  DEPS meshsense::test_support meshsense::dds meshsense::io meshsense::receiver meshsense::models
  LABELS security TIMEOUT 180)
target_compile_definitions(identity_security_test PRIVATE MESHSENSE_IDENTITY_SECURE=1)
add_dependencies(identity_security_test meshsense-ingest meshsense-fusion meshsense-planner)
