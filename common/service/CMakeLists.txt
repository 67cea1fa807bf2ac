meshsense_library(service
  SOURCES health.cc service.cc journal_config.cc
  PUBLIC_DEPS meshsense::dds meshsense::io meshsense::util meshsense::validate CLI11::CLI11
  PRIVATE_DEPS PkgConfig::SYSTEMD)

meshsense_test(service_test
  SOURCES test/health_test.cc test/service_threads_test.cc
  DEPS meshsense::service
  LABELS unit)
