# meshsense-fusion (issue 5): the ground station's fusion centre. The logic is a library (tested
# in-process); the executable wires it to DDS.
meshsense_library(fusion_core
  SOURCES fusion_core.cc seq_set.cc batch_worker.cc
  PUBLIC_DEPS meshsense::estimation meshsense::io meshsense::service meshsense::msg meshsense::validate)

meshsense_executable(meshsense-fusion
  SOURCES fusion_main.cc fusion_node.cc
  DEPS meshsense::fusion_core meshsense::service)

meshsense_test(fusion_test
  SOURCES test/seq_set_test.cc test/fusion_core_test.cc
  DEPS meshsense::fusion_core
  LABELS unit)
