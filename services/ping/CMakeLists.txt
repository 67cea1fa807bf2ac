meshsense_executable(meshsense-ping
  SOURCES ping_main.cc latency.cc pipeline.cc
  DEPS meshsense::dds meshsense::io meshsense::models meshsense::util meshsense::process CLI11::CLI11 nlohmann_json::nlohmann_json)
