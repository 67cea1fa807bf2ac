#pragma once
// meshsense-discovery: a Fast DDS Discovery Server (docs/deployment.md "Discovery Server"). The
// server is a participant of its own, with Fast DDS's well-known GUID prefix of its id, listening
// on the first of `dds.interfaces` at `discovery.port`; the service's ordinary participant (a
// client, with a fresh GUID every start) publishes its health, so a restarted server is heard at
// once (the server's own writers keep their GUIDs across restarts and restart their sequence
// numbers, which readers that knew the old instance discard).

#include <atomic>
#include <cstdint>
#include <memory>

#include "common/dds/participant.h"
#include "common/service/service.h"

namespace meshsense::discovery {

class DiscoveryNode final : public Node {
 public:
  explicit DiscoveryNode(Service& s);

 private:
  std::unique_ptr<dds::Participant> server_;
  std::atomic<int64_t> last_{-1};
};

}  // namespace meshsense::discovery
