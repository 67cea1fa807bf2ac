#pragma once
// The 13 topic types, in the order meshsense-topic-probe checks them (its "<Type> intact" lines),
// for the tests that run it (foundation, Cyclone DDS interop). No DDS here.

namespace meshsense::testing {

inline constexpr int kTopicCount = 13;
inline constexpr const char* kTopicTypes[kTopicCount] = {"VehicleState",    "Plan",
                                                         "RssiMeasurement", "BearingMeasurement",
                                                         "BackfillRequest", "MeasurementBatch",
                                                         "TargetEstimate",  "Heartbeat",
                                                         "LinkStatus",      "LinkModel",
                                                         "ServiceHealth",   "SimClock",
                                                         "DeliveryReport"};

}  // namespace meshsense::testing
