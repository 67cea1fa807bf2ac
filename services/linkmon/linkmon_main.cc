#include "linkmon_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"linkmon", "mesh link monitor: heartbeats, per-link delivery, link-model fit", {}, true},
      [](meshsense::Service& s) { return std::make_unique<meshsense::linkmon::LinkmonNode>(s); });
}
