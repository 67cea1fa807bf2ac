#pragma once
// meshsense-console's state model: what the ground-station page shows, built from the mission's
// topics (docs/console.md). No DDS entities and no I/O here: the node feeds samples in with their
// receipt time and asks for a JSON snapshot, so every rule below is unit-tested.
//
// Times: `rx_ns` is the console's steady clock when a sample arrived (staleness: how long since
// the ground station last heard something); stamp_ns inside samples is the mission clock (sim
// time in simulated missions) and is only shown.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/instance.h"
#include "meshsense/msg/estimate.h"
#include "meshsense/msg/health.h"
#include "meshsense/msg/measurement.h"
#include "meshsense/msg/mesh.h"
#include "meshsense/msg/vehicle.h"

namespace meshsense::console {

/// Where the HTTP server listens: an IPv4 literal (or "localhost") and a port.
struct ListenAddress {
  std::string host;
  int port = 0;
  /// True unless the address is a loopback one (127.0.0.0/8, localhost).
  bool AllInterfacesOrExternal() const;
};

/// Parses "HOST:PORT" (HOST an IPv4 literal or "localhost", PORT 1..65535); nullopt and `error`
/// set when it is not one.
std::optional<ListenAddress> ParseListen(const std::string& text, std::string* error);

/// A search prior (where the team is told to look before any estimate): planner's `search` list.
struct SearchPrior {
  uint32_t emitter_id = 0;
  double x_m = 0, y_m = 0, sigma_m = 0;
};

struct ConsoleOptions {
  double stale_s = 2.0;          ///< silent this long: a health row / an aircraft is stale
  double moved_window_s = 10.0;  ///< a counter "moved" when it changed within this window
  size_t track_points = 600;     ///< per aircraft; the track is thinned by half when full
  double track_spacing_m = 5.0;  ///< a new track point once the aircraft moved this far
  size_t history_points = 300;   ///< per emitter and estimator (2-sigma bound over time)
  std::vector<SearchPrior> priors;
  std::optional<std::array<double, 3>> base;  ///< configured base; else node 0's heartbeats
};

/// The 2-sigma ellipse of a 2x2 covariance [[xx, xy], [xy, yy]] (x North, y East): semi-axes
/// a >= b [m] (2 standard deviations along each principal axis) and the major axis' direction
/// from North towards East [rad].
struct Ellipse {
  double a_m = 0, b_m = 0, angle_rad = 0;
};
Ellipse TwoSigmaEllipse(double xx, double xy, double yy);

class ConsoleState {
 public:
  explicit ConsoleState(ConsoleOptions options = {});

  // Each returns false (and the caller counts and drops the sample) when the sample is malformed
  // (non-finite numbers, empty names, sizes that do not match).
  bool OnVehicleState(const msg::VehicleState& v, int64_t rx_ns);
  bool OnPlan(const msg::Plan& p, int64_t rx_ns);
  bool OnEstimate(const msg::TargetEstimate& e, int64_t rx_ns);
  bool OnLinkStatus(const msg::LinkStatus& l, int64_t rx_ns);
  bool OnLinkModel(const msg::LinkModel& m, int64_t rx_ns);
  bool OnHeartbeat(const msg::Heartbeat& h, int64_t rx_ns);
  bool OnHealth(const msg::ServiceHealth& h, int64_t rx_ns);
  bool OnDelivery(const msg::DeliveryReport& d, int64_t rx_ns);

  /// Everything the page shows at steady time now_ns (docs/console.md lists the keys).
  /// `pending_since_ns` in the result is the receipt time of the oldest change not yet in a
  /// snapshot (0: none): the page measures how long a change took to become visible.
  nlohmann::json Snapshot(int64_t now_ns);

  /// Samples accepted so far (all topics).
  uint64_t accepted() const { return accepted_; }

 private:
  struct Vehicle {
    msg::VehicleState last;
    int64_t rx_ns = 0;
    std::vector<std::pair<double, double>> track;
  };
  struct PlanView {
    msg::Plan last;
    int64_t rx_ns = 0;
  };
  struct EstimateView {
    msg::TargetEstimate last;
    int64_t rx_ns = 0;
    std::vector<std::pair<int64_t, double>> history;  // (stamp_ns, 2-sigma semi-major)
  };
  struct CounterHistory {
    uint64_t value = 0;
    std::deque<std::pair<int64_t, uint64_t>> samples;  // (rx_ns, value) inside the window
  };
  struct HealthView {
    msg::ServiceHealth last;
    int64_t rx_ns = 0;
    uint32_t restarts = 0;
    InstanceCount instance;
    std::map<std::string, CounterHistory> counters;
  };
  struct LinkView {
    msg::LinkStatus last;
    int64_t rx_ns = 0;
  };
  struct HeartbeatView {
    msg::Heartbeat last;
    int64_t rx_ns = 0;
  };

  void Changed(int64_t rx_ns);
  nlohmann::json Routes(int64_t now_ns) const;

  ConsoleOptions o_;
  std::map<uint32_t, Vehicle> vehicles_;
  std::map<uint32_t, PlanView> plans_;
  std::map<std::pair<uint32_t, int>, EstimateView> estimates_;  // (emitter, estimator)
  std::map<std::pair<uint32_t, uint32_t>, LinkView> links_;     // (from, to)
  std::optional<std::pair<msg::LinkModel, int64_t>> model_;
  std::map<uint32_t, HeartbeatView> heartbeats_;
  std::map<std::pair<uint32_t, std::string>, HealthView> health_;
  std::map<uint32_t, std::pair<msg::DeliveryReport, int64_t>> delivery_;  // by fusion node
  int64_t pending_since_ns_ = 0;
  uint64_t accepted_ = 0;
  uint64_t frame_ = 0;
};

}  // namespace meshsense::console
