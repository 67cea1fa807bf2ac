#include "discovery_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"discovery", "Fast DDS Discovery Server of the mesh (primary or backup)", {}, true},
      [](meshsense::Service& s) {
        return std::make_unique<meshsense::discovery::DiscoveryNode>(s);
      });
}
