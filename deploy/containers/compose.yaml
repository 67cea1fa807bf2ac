# The three-aircraft mission of deploy/scenarios/default.yaml in containers, one per node: the
# simulator, the ground station, its flight recorder and aircraft 1..3, on one internal network
# without DNS. Perfect
# links; faults by hand (deploy/containers/README.md). Brought up here with Debian 12's
# podman-compose 1.0.3 by `ctest -R container.compose_3_aircraft` (tests/containers/).
#
#   deploy/containers/make-image                                   (localhost/meshsense:latest)
#   podman network create --internal --disable-dns --subnet 198.18.100.0/24 \
#     --ip-range 198.18.100.0/29 meshsense_mesh                    (then restore net.ipv4.ip_forward)
#   export CONTAINERS_CONF=deploy/containers/containers.conf        (runc, no default ulimits)
#   podman-compose -p meshsense -f deploy/containers/compose.yaml up -d
#   podman logs -f meshsense_ground_1
#   podman-compose -p meshsense -f deploy/containers/compose.yaml down -v   (-v: fresh journals)
#
# Every node container runs meshsense-node, which starts the node's services (those with a section
# in its file) and restarts each one that exits, as systemd does on an aircraft; the engine
# restarts the container if meshsense-node itself fails. No node has a fixed address: the network
# hands out exactly six (--ip-range 198.18.100.0/29: .2 to .7, .1 is the bridge's), every node
# binds to the one it got (`dds.interfaces: [198.18.100.0/24]`) and names all six as its peers.
# Exactly six, because a peer address nobody answers ARP for stalls the sockets that send to it
# (docs/deployment.md, "Addresses by subnet"). That is also what lets podman-compose 1.0.3 run
# this file: it supports neither static addresses nor a container joining another's namespace.

# The image of deploy/containers/make-image (FROM scratch: the installed build and its libraries);
# no registry is needed or asked. MESHSENSE_IMAGE and MESHSENSE_NETWORK override the defaults
# (the test uses its own of both).
x-node: &node
  image: ${MESHSENSE_IMAGE:-localhost/meshsense:latest}
  pull_policy: never
  networks: [mesh]
  restart: on-failure
  stop_grace_period: 10s  # meshsense-node gives its services 5 s (node.stop_grace_s) of it

# Made beforehand (see above): internal and without DNS, so that nothing leaves the machine.
networks:
  mesh:
    external: true
    name: ${MESHSENSE_NETWORK:-meshsense_mesh}

volumes:
  run: {}          # the sim's run directory: receiver/autopilot endpoints, truth log
  ground-data: {}  # fusion.journal
  recordings: {}   # mission.mcap
  aircraft-1-data: {}
  aircraft-2-data: {}
  aircraft-3-data: {}

services:
  # The simulator: emulated autopilots and receivers, SimClock. The UDP autopilots bind to its
  # address on the mesh (--udp-host names the subnet) and the run directory says which. Arguments
  # as meshsense-mission passes them for `soak --duration 1800 --seed 1`: the flight plus the
  # drain margin (60 s + 120 s), receivers off after the flight. It stops at the end: "no" restart.
  sim:
    <<: *node
    hostname: sim
    restart: "no"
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
          --run-dir /run/meshsense-sim --udp-host 198.18.100.0/24 \
          --speed ${MESHSENSE_SPEED:-1} --seed 1 --duration 1980 --receivers-off-after 1800

  # Node 0, the ground station: fusion and the link monitor.
  ground:
    <<: *node
    hostname: ground
    depends_on: [sim]
    volumes:
      - ./config:/etc/meshsense:ro
      - ground-data:/var/lib/meshsense
    command: ["meshsense-node", "--config", "/etc/meshsense/node-0.yaml"]

  # The ground station's flight recorder: every topic to recordings/mission.mcap, closed and
  # indexed when the container stops (meshsense-node passes SIGTERM on, then waits 5 s).
  recorder:
    <<: *node
    hostname: recorder
    depends_on: [sim]
    volumes:
      - ./config:/etc/meshsense:ro
      - recordings:/var/lib/meshsense/recordings
    command: ["meshsense-node", "--config", "/etc/meshsense/recorder.yaml"]

  # Aircraft 1: serial (MAVLink over a pseudo-terminal) autopilot. Gateway, ingest, planner, link
  # monitor. Until the sim's endpoints exist the gateway and ingest exit and meshsense-node starts
  # them again (backoff 0.5 s doubling to 8 s).
  aircraft-1:
    <<: *node
    hostname: aircraft-1
    depends_on: [sim]
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-1-data:/var/lib/meshsense
    command: ["meshsense-node", "--config", "/etc/meshsense/node-1.yaml"]

  # Aircraft 2: UDP (MAVLink) autopilot at the sim's address, port chosen by the sim. The sim
  # writes "address:port" to aircraft-2-autopilot.udp; it goes into gateway.udp.remote
  # (placeholder @SIM_UDP_AIRCRAFT_2@ in node-2.yaml) before the node starts ($$: a literal $).
  aircraft-2:
    <<: *node
    hostname: aircraft-2
    depends_on: [sim]
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-2-data:/var/lib/meshsense
    command:
      - sh
      - -ec
      - |
        f=/run/meshsense-sim/aircraft-2-autopilot.udp
        while [ ! -s "$$f" ]; do sleep 0.2; done
        sed "s|@SIM_UDP_AIRCRAFT_2@|$$(cat "$$f")|" /etc/meshsense/node-2.yaml > /tmp/node-2.yaml
        exec meshsense-node --config /tmp/node-2.yaml

  # Aircraft 3: CAN autopilot over the sim's Unix seqpacket socket in the run directory.
  aircraft-3:
    <<: *node
    hostname: aircraft-3
    depends_on: [sim]
    volumes:
      - ./config:/etc/meshsense:ro
      - run:/run/meshsense-sim
      - /dev/pts:/dev/pts
      - aircraft-3-data:/var/lib/meshsense
    command: ["meshsense-node", "--config", "/etc/meshsense/node-3.yaml"]
