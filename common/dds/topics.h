#pragma once
/// Topic names and the QoS profile of every meshsense topic (ARCHITECTURE.md's table).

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

namespace meshsense::dds {

/// TopicTraits<T>::PubSubType is the generated type support; kName is the topic name and the name
/// of its data_writer / data_reader profiles in deploy/qos/meshsense.xml.
template <class T>
struct TopicTraits;

#define MESHSENSE_TOPIC(Type)                              \
  template <>                                              \
  struct TopicTraits<::meshsense::msg::Type> {             \
    using PubSubType = ::meshsense::msg::Type##PubSubType; \
    static constexpr const char* kName = #Type;            \
  }

MESHSENSE_TOPIC(VehicleState);
MESHSENSE_TOPIC(Plan);
MESHSENSE_TOPIC(RssiMeasurement);
MESHSENSE_TOPIC(BearingMeasurement);
MESHSENSE_TOPIC(BackfillRequest);
MESHSENSE_TOPIC(MeasurementBatch);
MESHSENSE_TOPIC(TargetEstimate);
MESHSENSE_TOPIC(Heartbeat);
MESHSENSE_TOPIC(LinkStatus);
MESHSENSE_TOPIC(LinkModel);
MESHSENSE_TOPIC(ServiceHealth);
MESHSENSE_TOPIC(SimClock);

#undef MESHSENSE_TOPIC

}  // namespace meshsense::dds
