# meshsense-discovery: a Fast DDS Discovery Server as a meshsense service (health, READY, logs).
meshsense_executable(meshsense-discovery
  SOURCES discovery_main.cc discovery_node.cc
  DEPS meshsense::service)
