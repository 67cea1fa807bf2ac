# datapath integration tests (issue 5): real meshsense-ingest and meshsense-fusion processes.
meshsense_test(datapath_integration_test
  SOURCES datapath_test.cc datapath_harness.cc
  DEPS meshsense::test_support meshsense::dds meshsense::io meshsense::receiver meshsense::models
  LABELS integration TIMEOUT 180)
add_dependencies(datapath_integration_test meshsense-ingest meshsense-fusion)
