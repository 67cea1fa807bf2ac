#pragma once
/// Topic names and the QoS profile of every meshsense topic (docs/architecture.md's table).

#include "meshsense/msg/estimate.h"
#include "meshsense/msg/estimatePubSubTypes.h"
#include "meshsense/msg/health.h"
#include "meshsense/msg/healthPubSubTypes.h"
#include "meshsense/msg/measurement.h"
#include "meshsense/msg/measurementPubSubTypes.h"
#include "meshsense/msg/mesh.h"
#include "meshsense/msg/meshPubSubTypes.h"
#include "meshsense/msg/vehicle.h"
#include "meshsense/msg/vehiclePubSubTypes.h"

#include <cstdint>
#include <string>

namespace meshsense::dds {

/// TopicTraits<T>::PubSubType is the generated type support; kName is the topic name and the name
/// of its data_writer / data_reader profiles in deploy/qos/meshsense.xml. kPerNode topics carry one
/// node's own data: their writers publish in the DDS partition "n<node_id>" of their participant
/// and their readers read every "n*" partition, so DDS Security permissions can let node n publish
/// only in its own partition (docs/architecture.md: an aircraft's certificate publishes only its
/// own vehicle's data). The other topics live in the default partition and are restricted by name.
/// BackfillRequest is per-node too although only the ground station writes it: in "n0", so an
/// aircraft's ingest can tell (Reader::WriterNode) that a request really comes from node 0.
template <class T>
struct TopicTraits;

#define MESHSENSE_TOPIC(Type, per_node)                    \
  template <>                                              \
  struct TopicTraits<::meshsense::msg::Type> {             \
    using PubSubType = ::meshsense::msg::Type##PubSubType; \
    static constexpr const char* kName = #Type;            \
    static constexpr bool kPerNode = per_node;             \
  }

MESHSENSE_TOPIC(VehicleState, true);
MESHSENSE_TOPIC(Plan, true);
MESHSENSE_TOPIC(RssiMeasurement, true);
MESHSENSE_TOPIC(BearingMeasurement, true);
MESHSENSE_TOPIC(MeasurementBatch, true);
MESHSENSE_TOPIC(Heartbeat, true);
MESHSENSE_TOPIC(LinkStatus, true);
MESHSENSE_TOPIC(ServiceHealth, true);
MESHSENSE_TOPIC(DeliveryReport, true);
MESHSENSE_TOPIC(BackfillRequest, true);
MESHSENSE_TOPIC(TargetEstimate, false);
MESHSENSE_TOPIC(LinkModel, false);
MESHSENSE_TOPIC(SimClock, false);

#undef MESHSENSE_TOPIC

/// The partition a participant of node `node_id` writes its per-node topics in.
inline std::string NodePartition(uint32_t node_id) { return "n" + std::to_string(node_id); }
/// The partition expression readers of per-node topics use.
inline constexpr const char* kAllNodesPartition = "n*";

}  // namespace meshsense::dds
