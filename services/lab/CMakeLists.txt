meshsense_executable(meshsense-lab
  SOURCES lab_main.cc lab_estimation.cc lab_planning.cc
  DEPS meshsense::models CLI11::CLI11 nlohmann_json::nlohmann_json)
