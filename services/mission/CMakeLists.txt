meshsense_executable(meshsense-mission
  SOURCES mission_main.cc mission.cc mission_start.cc mission_configs.cc mission_mesh.cc mission_faults.cc
          mission_report.cc observer.cc ground_watch.cc report.cc report_mesh.cc containers.cc
          discovery_traffic.cc
  DEPS meshsense::dds meshsense::io meshsense::service meshsense::netns meshsense::mesh meshsense::process
       meshsense::sim_core
       meshsense::console_core
       CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(meshsense-mission PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
