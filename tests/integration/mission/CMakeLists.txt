# mission integration tests (issues 7, 11): whole simulated missions, every service its own process,
# every node in its own network namespace, packets forwarded hop by hop; the epoch protocol under loss.
meshsense_test(mission_integration_test
  SOURCES mission_test.cc
  DEPS meshsense::test_support nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 600)
add_dependencies(mission_integration_test meshsense-mission meshsense-sim meshsense-fusion
  meshsense-ingest meshsense-planner meshsense-linkmon meshsense-gateway)

