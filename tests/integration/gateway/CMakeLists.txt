# Gateway and simulator integration tests: MAVLink interop against node-mavlink, real sim and
# gateway processes in closed loop.
meshsense_test(mavlink_interop_test
  SOURCES mavlink_interop_test.cc
  DEPS meshsense::test_support meshsense::protocol nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 120)
