meshsense_executable(meshsense-lab
  SOURCES lab_main.cc lab_estimation.cc lab_planning.cc lab_planning_hierarchy.cc lab_planning_loop.cc
          lab_planning_optimizers.cc
  DEPS meshsense::models meshsense::estimation meshsense::planning meshsense::planning_json meshsense::planning_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
