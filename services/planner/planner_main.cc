#include "planner_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"planner", "communication-aware path planner (hierarchical, one per aircraft)", {}, true},
      [](meshsense::Service& s) { return std::make_unique<meshsense::planner::PlannerNode>(s); });
}
