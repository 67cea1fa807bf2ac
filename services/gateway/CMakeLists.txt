# meshsense-gateway: Plan -> autopilot setpoints and loiter commands, telemetry -> VehicleState.
meshsense_library(gateway_core
  SOURCES gateway_core.cc
  PUBLIC_DEPS meshsense::autopilot meshsense::models meshsense::service meshsense::validate)
meshsense_library(gateway_node
  SOURCES gateway_node.cc
  PUBLIC_DEPS meshsense::gateway_core meshsense::dds meshsense::service)
meshsense_executable(meshsense-gateway
  SOURCES gateway_main.cc
  DEPS meshsense::gateway_node)

meshsense_test(gateway_failsafe_test
  SOURCES test/gateway_failsafe_test.cc
  DEPS meshsense::gateway_node
  LABELS unit)
