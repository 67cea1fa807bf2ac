# Planning core (issue 4): the communication-aware information utility (modified and full mutual
# information), the GA, the hierarchical / centralised planners and the receding-horizon loop.
# Pure C++ and Eigen: no DDS, no I/O.
meshsense_library(planning
  SOURCES scenario.cc utility.cc utility_kernel.cc utility_reference.cc full_mi.cc ga.cc planner.cc centralised.cc roles.cc
  PUBLIC_DEPS meshsense::models Eigen3::Eigen)
# The utility's filter kernel has AVX2 / AVX-512 clones that must round exactly like the baseline
# build (docs/planning.md, "Scale"): no fused multiply-adds.
# The evaluator and the reference keep the same flag, so that the split changed no rounding.
set_source_files_properties(utility.cc utility_kernel.cc utility_reference.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The eval-utility document (docs/contracts.md), kept out of the core so it needs no JSON library.
meshsense_library(planning_json
  SOURCES scenario_json.cc
  PUBLIC_DEPS meshsense::planning nlohmann_json::nlohmann_json)

# The receding-horizon closed loop (needs the estimation core's UKF).
meshsense_library(planning_sim
  SOURCES closed_loop.cc
  PUBLIC_DEPS meshsense::planning meshsense::estimation)

meshsense_test(planning_test
  SOURCES test/utility_test.cc test/full_mi_test.cc test/ga_test.cc test/planner_test.cc
          test/roles_test.cc
  DEPS meshsense::planning
  LABELS unit)

meshsense_test(planning_json_test
  SOURCES test/scenario_json_test.cc
  DEPS meshsense::planning_json
  LABELS unit)

meshsense_test(planning_sim_test
  SOURCES test/closed_loop_test.cc
  DEPS meshsense::planning_sim meshsense::lab
  LABELS unit)
