#pragma once
/// meshsense-fusion: the ground station's fusion centre (docs/architecture.md). The node wires
/// FusionCore (fusion_core.h, pure) and the batch worker to DDS; fusion_main.cc is the process.

#include <memory>

#include "common/service/service.h"

namespace meshsense::fusion {

/// The service's Node: reads its config section (a wrong key or value fails the start with the
/// key named), opens its journal and wires its core to the topics.
std::unique_ptr<Node> MakeFusionNode(Service& s);

}  // namespace meshsense::fusion
