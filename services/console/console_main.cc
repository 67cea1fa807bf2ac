#include "services/console/console_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"console",
       "ground-station console: the mission live in a web page (docs/console.md)",
       {},
       true},
      [](meshsense::Service& s) { return std::make_unique<meshsense::console::ConsoleNode>(s); });
}
