# Emulated mesh for simulated missions and soak tests: network namespaces, a bridge, nftables
# drops. Runs ip(8) and nft(8); needs root (or CAP_NET_ADMIN and CAP_SYS_ADMIN).
meshsense_library(netns
  SOURCES command.cc mesh.cc forward.cc
  PUBLIC_DEPS Threads::Threads)

meshsense_test(netns_test
  SOURCES test/mesh_test.cc test/forward_test.cc
  DEPS meshsense::netns
  LABELS integration
  TIMEOUT 120)
