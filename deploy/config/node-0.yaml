# /etc/meshsense/node-0.yaml: the ground station (meshsense-fusion, meshsense-linkmon@0,
# meshsense-console).
# Installed by deploy/install when absent; edit the mesh addresses before starting. Every key and
# its default: docs/topics.md (node_id, clock, log_level, dds), docs/datapath.md (fusion),
# docs/operations.md. A typo is refused at start-up with the file and key named.
node_id: 0
clock: system
log_level: info
vehicles: [1, 2, 3]             # the mission's aircraft (docs/topics.md, "Validation")
dds:
  domain_id: 10
  shm: false                      # the mesh is the only way between nodes
  interfaces: [198.18.1.10]       # this node's mesh (bat0) address
  # Discovery through the mesh's two Discovery Servers (docs/deployment.md "Discovery Server"):
  # meshsense-discovery@0 on the ground station, @1 on aircraft 1 (deploy/config/discovery-*.yaml;
  # deploy/install enables the one a node runs). A ninth of unicast peers' steady discovery
  # traffic at this size, and a restarted service is heard again at the ground sooner.
  discovery_server: 198.18.1.10          # the primary, port 11811 unless "ip:port"
  discovery_server_backup: 198.18.1.11   # the backup
  # Or, the fallback, unicast initial peers: drop the two lines above and set
  #   peers: [198.18.1.10, 198.18.1.11, 198.18.1.12, 198.18.1.13]   # every node's mesh address
  #   max_initial_peers: 8
  # security:                     # DDS Security (docs/security.md, deploy/security/make-pki)
  #   ca: /etc/meshsense/security/ca.pem
  #   certificate: /etc/meshsense/security/cert.pem
  #   private_key: /etc/meshsense/security/key.pem
  #   governance: /etc/meshsense/security/governance.p7s
  #   permissions: /etc/meshsense/security/permissions.p7s
  #   crl: /etc/meshsense/security/crl.pem
fusion:
  journal: /var/lib/meshsense/fusion.journal
linkmon:
  position: [0, 0, 2]             # the ground antenna in the mission's local frame [m]
console:
  listen: 127.0.0.1:8080          # the web page (docs/console.md); loopback only: use an SSH tunnel
  # base: [0, 0, 2]               # default: where node 0's link monitor says the base is
  # search:                       # search priors to draw (the planners' `search` list)
  #   - {emitter_id: 1, x_m: 200, y_m: 150, sigma_m: 300}
