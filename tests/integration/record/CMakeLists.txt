# record / replay integration tests (issue 13): real meshsense-record, -replay, -ingest and
# -fusion processes; the MCAP files read back by the npm readers Foxglove uses.
meshsense_test(record_interop_test
  SOURCES record_interop_test.cc
  DEPS meshsense::datapath_harness meshsense::mcap nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 120)
add_dependencies(record_interop_test meshsense-record)
meshsense_test(record_replay_test
  SOURCES record_replay_test.cc
  DEPS meshsense::datapath_harness meshsense::mcap
  LABELS integration TIMEOUT 180)
add_dependencies(record_replay_test meshsense-record meshsense-replay meshsense-ingest
  meshsense-fusion)
