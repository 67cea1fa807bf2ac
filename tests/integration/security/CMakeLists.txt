meshsense_executable(meshsense-secprobe
  SOURCES secprobe.cc
  DEPS meshsense::dds CLI11::CLI11
  TEST_TOOL)

meshsense_test(security_test
  SOURCES security_test.cc
  DEPS meshsense::test_support
  LABELS security
  TIMEOUT 300)
