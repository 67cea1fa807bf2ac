meshsense_library(service
  SOURCES health.cc service.cc notify_listener.cc
  PUBLIC_DEPS meshsense::dds meshsense::util meshsense::validate CLI11::CLI11
  PRIVATE_DEPS PkgConfig::SYSTEMD)
