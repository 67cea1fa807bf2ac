# receiver line parsing (issue 5): the RF receivers' serial line formats. Pure: no I/O, no DDS.
meshsense_library(receiver
  SOURCES line.cc
  PRIVATE_DEPS meshsense::models)

meshsense_test(receiver_test
  SOURCES test/line_test.cc
  DEPS meshsense::receiver
  LABELS unit)
target_compile_definitions(receiver_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
