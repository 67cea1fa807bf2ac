# pagmo (Debian libpagmo-dev) only for `meshsense-lab optimizers`, the optimiser comparison.
find_package(pagmo REQUIRED)

meshsense_executable(meshsense-lab
  SOURCES lab_main.cc lab_estimation.cc lab_planning.cc lab_planning_hierarchy.cc lab_planning_loop.cc
          lab_planning_optimizers.cc lab_mission.cc
  DEPS meshsense::models meshsense::estimation meshsense::planning meshsense::planning_json meshsense::planning_sim meshsense::lab meshsense::planner_core meshsense::sim_core Pagmo::pagmo CLI11::CLI11 nlohmann_json::nlohmann_json)

meshsense_test(lab_mission_test
  SOURCES test/lab_mission_test.cc
  DEPS meshsense::test_support nlohmann_json::nlohmann_json
  LABELS integration)
add_dependencies(lab_mission_test meshsense-lab)
