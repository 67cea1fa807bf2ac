# Three-aircraft mission of deploy/scenarios/default.yaml in containers, mirroring the network
# namespace soak of `meshsense-mission soak` (docs/mission.md), with perfect links and no faults.
# The tested way to run the services in containers is `meshsense-mission --containers IMAGE`
# (docs/containers.md); this file has not been brought up here (deploy/containers/README.md).
#
#   deploy/containers/make-image                                    (localhost/meshsense:latest)
#   docker compose -f deploy/containers/compose.yaml up             (or podman-compose, rootful)
#   docker compose -f deploy/containers/compose.yaml down -v        (-v: fresh journals next time)
#
# One container per node holds the node's network namespace and static address (ground,
# aircraft-1..3; the sim is a single process and holds its own). Every service runs in its own
# container inside its node's namespace (network_mode: service:<node>), as meshsense-mission runs
# every service in its own PID and mount namespace inside its node's network namespace.

name: meshsense

# The image of deploy/containers/make-image (FROM scratch: the installed build and its libraries);
# no registry is needed or asked.
x-image: &image
  image: localhost/meshsense:latest
  pull_policy: never

# A node: holds the network namespace (the services join it). NET_ADMIN only so that nft can be run
# in it by hand to drop links (README.md); nothing in the mission needs it.
x-node: &node
  <<: *image
  command: ["sleep", "infinity"]
  init: true
  cap_add: [NET_ADMIN]
  restart: unless-stopped

# A service: restarted when it fails, like systemd's Restart=on-failure and the mission's
# supervisor; SIGTERM then SIGKILL after 5 s, like TimeoutStopSec=5s and the mission's stop.
# ipc: host: Fast DDS data sharing maps segments in /dev/shm between the participants of one node
# (one host id), so they must see one /dev/shm (docs/containers.md, "Shared memory").
x-service: &service
  <<: *image
  ipc: host
  restart: on-failure
  stop_grace_period: 5s
  depends_on:
    sim:
      condition: service_healthy

# Made beforehand, internal and without DNS so that nothing is forwarded off the machine:
#   podman network create --internal --disable-dns --subnet 198.18.100.0/24 meshsense_mesh
networks:
  mesh:
    external: true
    name: meshsense_mesh

volumes:
  run: {}          # the sim's run directory: receiver/autopilot endpoints, truth log
  ground-data: {}  # fusion.journal
  aircraft-1-data: {}
  aircraft-2-data: {}
  aircraft-3-data: {}

services:
  # The simulator: emulated autopilots and receivers, SimClock. Its address is the UDP autopilots'
  # (--udp-host). Arguments as meshsense-mission passes them for `soak --duration 1800 --seed 1`:
  # the flight plus the drain margin (60 s + 120 s), receivers off after the flight.
  sim:
    <<: *image
    hostname: sim
    ipc: host
    networks:
      mesh:
        ipv4_address: 198.18.100.2
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      # Receivers (and aircraft 1's serial autopilot) are pseudo-terminals; the run directory holds
      # symlinks to /dev/pts/N. The sim and the containers that open them must see one devpts
      # instance: the host's (README.md, "Pseudo-terminals").
      - /dev/pts:/dev/pts
    command:
      - sh
      - -ec
      - |
        rm -f /run/meshsense-sim/endpoints.json /run/meshsense-sim/*.udp
        exec meshsense-sim --config /etc/meshsense/sim.yaml --node-id 999 \
          --scenario /usr/local/share/meshsense/scenarios/default.yaml \
          --run-dir /run/meshsense-sim --udp-host 198.18.100.2 \
          --speed 1 --seed 1 --duration 1980 --receivers-off-after 1800
    # endpoints.json is written once every endpoint exists, before READY (docs/scenarios.md).
    healthcheck:
      test: ["CMD", "test", "-s", "/run/meshsense-sim/endpoints.json"]
      interval: 1s
      timeout: 1s
      retries: 60
    restart: "no"
    stop_grace_period: 5s

  # Node 0: the ground station.
  ground:
    <<: *node
    hostname: ground
    networks:
      mesh:
        ipv4_address: 198.18.100.10
  ground-fusion:
    <<: *service
    network_mode: "service:ground"
    volumes:
      - ./config:/etc/meshsense:ro
      - ground-data:/var/lib/meshsense
    command: ["meshsense-fusion", "--config", "/etc/meshsense/node-0.yaml", "--node-id", "0"]
  ground-linkmon:
    <<: *service
    network_mode: "service:ground"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-linkmon", "--config", "/etc/meshsense/node-0.yaml", "--node-id", "0"]

  # Aircraft 1: serial (MAVLink over a pseudo-terminal) autopilot.
  aircraft-1:
    <<: *node
    hostname: aircraft-1
    networks:
      mesh:
        ipv4_address: 198.18.100.11
  aircraft-1-gateway:
    <<: *service
    network_mode: "service:aircraft-1"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
    command: ["meshsense-gateway", "--config", "/etc/meshsense/node-1.yaml", "--node-id", "1"]
  aircraft-1-ingest:
    <<: *service
    network_mode: "service:aircraft-1"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-1-data:/var/lib/meshsense
    command: ["meshsense-ingest", "--config", "/etc/meshsense/node-1.yaml", "--node-id", "1"]
  aircraft-1-planner:
    <<: *service
    network_mode: "service:aircraft-1"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-planner", "--config", "/etc/meshsense/node-1.yaml", "--node-id", "1"]
  aircraft-1-linkmon:
    <<: *service
    network_mode: "service:aircraft-1"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-linkmon", "--config", "/etc/meshsense/node-1.yaml", "--node-id", "1"]

  # Aircraft 2: UDP (MAVLink) autopilot on the sim's address, port chosen by the sim.
  aircraft-2:
    <<: *node
    hostname: aircraft-2
    networks:
      mesh:
        ipv4_address: 198.18.100.12
  aircraft-2-gateway:
    <<: *service
    network_mode: "service:aircraft-2"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
    # The sim writes "198.18.100.2:<port>" to aircraft-2-autopilot.udp before it is healthy; put it
    # into gateway.udp.remote ($$: a literal $ for compose).
    command:
      - sh
      - -ec
      - |
        f=/run/meshsense-sim/aircraft-2-autopilot.udp
        while [ ! -s "$$f" ]; do sleep 0.2; done
        sed "s|@SIM_UDP_AIRCRAFT_2@|$$(cat "$$f")|" /etc/meshsense/node-2.yaml > /tmp/node-2.yaml
        exec meshsense-gateway --config /tmp/node-2.yaml --node-id 2
  aircraft-2-ingest:
    <<: *service
    network_mode: "service:aircraft-2"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-2-data:/var/lib/meshsense
    command: ["meshsense-ingest", "--config", "/etc/meshsense/node-2.yaml", "--node-id", "2"]
  aircraft-2-planner:
    <<: *service
    network_mode: "service:aircraft-2"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-planner", "--config", "/etc/meshsense/node-2.yaml", "--node-id", "2"]
  aircraft-2-linkmon:
    <<: *service
    network_mode: "service:aircraft-2"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-linkmon", "--config", "/etc/meshsense/node-2.yaml", "--node-id", "2"]

  # Aircraft 3: CAN autopilot over the sim's Unix seqpacket socket in the run directory.
  aircraft-3:
    <<: *node
    hostname: aircraft-3
    networks:
      mesh:
        ipv4_address: 198.18.100.13
  aircraft-3-gateway:
    <<: *service
    network_mode: "service:aircraft-3"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
    command: ["meshsense-gateway", "--config", "/etc/meshsense/node-3.yaml", "--node-id", "3"]
  aircraft-3-ingest:
    <<: *service
    network_mode: "service:aircraft-3"
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-3-data:/var/lib/meshsense
    command: ["meshsense-ingest", "--config", "/etc/meshsense/node-3.yaml", "--node-id", "3"]
  aircraft-3-planner:
    <<: *service
    network_mode: "service:aircraft-3"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-planner", "--config", "/etc/meshsense/node-3.yaml", "--node-id", "3"]
  aircraft-3-linkmon:
    <<: *service
    network_mode: "service:aircraft-3"
    volumes:
      - ./config:/etc/meshsense:ro
    command: ["meshsense-linkmon", "--config", "/etc/meshsense/node-3.yaml", "--node-id", "3"]
