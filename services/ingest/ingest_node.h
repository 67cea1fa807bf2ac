#pragma once
/// meshsense-ingest: one per aircraft (docs/architecture.md). The node owns the serial port's
/// reader thread and wires IngestCore (ingest_core.h, pure) to DDS; ingest_main.cc is the process.

#include <memory>

#include "common/service/service.h"

namespace meshsense::ingest {

/// The service's Node: reads its config section (a wrong key or value fails the start with the
/// key named), opens its journal and wires its core to the topics.
std::unique_ptr<Node> MakeIngestNode(Service& s);

}  // namespace meshsense::ingest
