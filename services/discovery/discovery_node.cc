#include "discovery_node.h"

#include <stdexcept>

#include <spdlog/spdlog.h>

namespace meshsense::discovery {

DiscoveryNode::DiscoveryNode(Service& s) {
  const Config& c = s.section();
  dds::DdsOptions o = s.participant().options();
  o.discovery_server_id = c.GetInRange<int>("server_id", 0, 0, 255);
  o.discovery_server_port = c.GetInRange<uint16_t>("port", o.discovery_server_port, 1, 65535);
  // A restarted server keeps its GUID and restarts its sequence numbers, which clients that still
  // hold the old instance discard: a lease shorter than an outage makes them drop it and connect
  // afresh (docs/deployment.md "Discovery Server"). 0: the profile's 300 s.
  o.discovery_server_lease_s = c.GetInRange<double>("lease_s", 5.0, 0.0, 3600.0);
  if (o.interfaces.empty())
    c.Fail("server_id", "needs dds.interfaces: the address the server listens on");
  o.name = "meshsense-discovery-server-" + std::to_string(o.discovery_server_id);
  server_ = std::make_unique<dds::Participant>(o);
  spdlog::info("Discovery Server {} listening on {}:{}", o.discovery_server_id,
               o.interfaces.front(), o.discovery_server_port);
  // Participants the server knows: its clients (this service's own client among them) and the
  // other server.
  s.OnHealth([this](Health& h) {
    const int64_t n = server_->Participants();
    h.Set("server_participants", static_cast<uint64_t>(n));
    if (last_.exchange(n) != n) spdlog::info("{} participants known", n);
  });
}

}  // namespace meshsense::discovery
