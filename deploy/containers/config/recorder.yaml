# The ground station's flight recorder for deploy/containers/compose.yaml: every topic of the
# mission to an MCAP file (docs/operations.md, "Recording a flight") in the `recordings` volume, closed and indexed when
# the container stops. Its own container (its own address) beside the ground station's services.
node_id: 0
clock: sim
log_level: info
dds:
  domain_id: 10
  shm: false
  # This node binds to whatever address the engine gave it on the mesh network (docs/deployment.md,
  # "Addresses by subnet"); the peers are the network's whole address range (compose.yaml).
  interfaces: [198.18.100.0/24]
  peers: [198.18.100.2, 198.18.100.3, 198.18.100.4, 198.18.100.5, 198.18.100.6, 198.18.100.7]
  max_initial_peers: 8
record:
  output: /var/lib/meshsense/recordings/mission.mcap
