#pragma once
// VehicleState round trips between two processes, through our layer and through plain Fast DDS.

#include <cstdint>
#include <string>
#include <vector>

namespace meshsense::ping {

enum class Layer { kOurs, kRaw };
enum class Style { kWaitSet, kListener };

struct RoundTripResult {
  std::vector<double> one_way_us;  // round trip / 2, per delivered sample
  uint64_t lost = 0;
};

struct Endpoints {
  std::string request_topic;
  std::string reply_topic;
  bool shm = true;
  bool udp = true;
};

/// The echo side (run in a child process): answers every request until `stop_after` samples or
/// the driver goes quiet for `idle_s`.
int RunEcho(Layer layer, Style style, const Endpoints& e, uint64_t stop_after, double idle_s);

/// The driver side: `warmup` + `samples` round trips, one in flight at a time.
RoundTripResult RunDriver(Layer layer, Style style, const Endpoints& e, uint64_t samples,
                          uint64_t warmup);

}  // namespace meshsense::ping
