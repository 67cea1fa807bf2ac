# /etc/meshsense/discovery-0.yaml: meshsense-discovery@0, Discovery Server 0 (the primary, on the ground station).
# The server listens on the first of dds.interfaces at discovery.port; the other server is its
# peer, so each knows every participant. docs/deployment.md "Discovery Server".
node_id: 0
clock: system
log_level: info
dds:
  domain_id: 10
  shm: false
  interfaces: [198.18.1.10]
  discovery_server: 198.18.1.10   # this service's own client participant (its health)
  discovery_server_backup: 198.18.1.11
discovery:
  server_id: 0
  port: 11811
  lease_s: 5                      # clients reconnect to a restarted server after this
