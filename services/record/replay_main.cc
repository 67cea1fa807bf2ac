// meshsense-replay: an MCAP recording back onto a DDS domain, with the original timing.
#include "services/record/replay_node.h"

int main(int argc, char** argv) {
  static meshsense::record::ReplayFlags flags;
  return meshsense::ServiceMain(
      argc, argv,
      {"replay", "publish an MCAP recording back onto a DDS domain",
       [](CLI::App& app) { meshsense::record::AddReplayFlags(app, flags); }, true},
      [](meshsense::Service& s) {
        return std::make_unique<meshsense::record::ReplayNode>(s, flags);
      });
}
