# meshsense-node: the services of one node under one supervising process (one container per node).
meshsense_library(node_core
  SOURCES node_core.cc
  PUBLIC_DEPS meshsense::process meshsense::util)

meshsense_executable(meshsense-node
  SOURCES node_main.cc
  DEPS meshsense::node_core CLI11::CLI11)

meshsense_test(node_test
  SOURCES test/node_core_test.cc
  DEPS meshsense::node_core
  LABELS unit)
