meshsense_library(util
  SOURCES config.cc log.cc clock.cc thread.cc search_areas.cc address.cc
  PUBLIC_DEPS yaml-cpp spdlog::spdlog Threads::Threads)

meshsense_test(util_test
  SOURCES test/config_test.cc test/clock_test.cc test/thread_test.cc test/units_test.cc
          test/address_test.cc test/instance_test.cc
  DEPS meshsense::util
  LABELS unit)
