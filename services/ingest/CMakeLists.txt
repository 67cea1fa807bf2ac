# meshsense-ingest (issue 5): one per aircraft. The logic is a library (tested in-process); the
# executable wires it to the serial port and to DDS.
meshsense_library(ingest_core
  SOURCES ingest_core.cc pose_buffer.cc
  PUBLIC_DEPS meshsense::receiver meshsense::io meshsense::service meshsense::msg meshsense::validate)

meshsense_executable(meshsense-ingest
  SOURCES ingest_main.cc ingest_node.cc
  DEPS meshsense::ingest_core meshsense::service)

meshsense_test(ingest_test
  SOURCES test/ingest_core_test.cc test/pose_buffer_test.cc
  DEPS meshsense::ingest_core
  LABELS unit)
