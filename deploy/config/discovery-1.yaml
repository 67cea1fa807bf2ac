# /etc/meshsense/discovery-1.yaml: meshsense-discovery@1, Discovery Server 1 (the backup, on aircraft 1).
# The server listens on the first of dds.interfaces at discovery.port; the other server is its
# peer, so each knows every participant. docs/deployment.md "Discovery Server".
node_id: 1
clock: system
log_level: info
dds:
  domain_id: 10
  shm: false
  interfaces: [198.18.1.11]
  discovery_server: 198.18.1.10   # this service's own client participant (its health)
  discovery_server_backup: 198.18.1.11
discovery:
  server_id: 1
  port: 11811
  lease_s: 5                      # clients reconnect to a restarted server after this
