// meshsense-gateway: one per aircraft; flies the current Plan through the autopilot (MAVLink 2
// over serial or UDP, or the meshsense CAN frame set) and publishes VehicleState from telemetry.

#include "common/service/service.h"
#include "services/gateway/gateway_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"gateway",
       "autopilot gateway: Plan -> turn-rate setpoints, telemetry -> VehicleState",
       {},
       true},
      [](meshsense::Service& s) { return std::make_unique<meshsense::gateway::GatewayNode>(s); });
}
