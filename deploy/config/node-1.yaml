# /etc/meshsense/node-1.yaml: aircraft 1 (meshsense-ingest@1, -gateway@1, -planner@1, -linkmon@1).
# Copy to node-N.yaml for aircraft N and change node_id, vehicle_id, interfaces and priority.
# Keys: docs/topics.md, docs/receiver.md (ingest), docs/mavlink.md and docs/can.md (gateway),
# docs/planner.md (planner), docs/operations.md.
node_id: 1
clock: system
log_level: info
vehicles: [1, 2, 3]             # the mission's aircraft (docs/topics.md, "Validation")
dds:
  domain_id: 10
  shm: false
  interfaces: [198.18.1.11]
  # Discovery through the mesh's two Discovery Servers (docs/deployment.md "Discovery Server"):
  # meshsense-discovery@0 on the ground station, @1 on aircraft 1 (deploy/config/discovery-*.yaml;
  # deploy/install enables the one a node runs). A ninth of unicast peers' steady discovery
  # traffic at this size, and a restarted service is heard again at the ground sooner.
  discovery_server: 198.18.1.10          # the primary, port 11811 unless "ip:port"
  discovery_server_backup: 198.18.1.11   # the backup
  # Or, the fallback, unicast initial peers: drop the two lines above and set
  #   peers: [198.18.1.10, 198.18.1.11, 198.18.1.12, 198.18.1.13]   # every node's mesh address
  #   max_initial_peers: 8
ingest:
  vehicle_id: 1
  device: /dev/ttyUSB0            # the 433 MHz receiver
  baud: 57600
  journal: /var/lib/meshsense/ingest-1.journal
gateway:
  vehicle_id: 1
  airframe: tempest
  autopilot: serial               # serial | udp | can
  origin: {lat_deg: 40.13, lon_deg: -105.24, alt_m: 1700}   # the mission's local-frame origin
  serial:
    device: /dev/ttyACM0          # the autopilot's telemetry port (MAVLink 2)
planner:
  vehicle_id: 1
  order: given
  priority: [1, 2, 3]
  comm: multihop
  airframe: tempest
  altitude_m: 100
  base: [0, 0, 2]
  listen_radius_m: 800
  # search:                       # where to look until the first estimate (docs/planner.md)
  #   - {emitter_id: 1, x_m: 850, y_m: 500, sigma_m: 300}
linkmon:
  vehicle_id: 1
