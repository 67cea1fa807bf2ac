#pragma once
// The link monitor's inputs, free of DDS endpoints: heartbeats of the other nodes (validated,
// then per-link delivery and, with the fit on, (distance, delivered) observations of the
// heartbeats that crossed one hop) and this vehicle's own VehicleState (its position for the
// distances). The node and the fuzz targets run the same code.

#include <cstdint>
#include <map>

#include <Eigen/Core>

#include "common/mesh/delivery.h"
#include "common/mesh/link_fit.h"
#include "common/service/health.h"
#include "common/validate/validate.h"
#include "meshsense/msg/mesh.h"
#include "meshsense/msg/vehicle.h"

namespace meshsense::linkmon {

struct LinkmonOptions {
  uint32_t node_id = 0;
  uint32_t vehicle_id = 0;  ///< whose VehicleState is this node's position (0: none)
  Eigen::Vector3d static_position = Eigen::Vector3d(0, 0, 2);
  double window_s = 10.0;
  bool fit = false;  ///< collect observations for the link-model fit
  validate::Limits limits;
};

class LinkmonCore {
 public:
  LinkmonCore(LinkmonOptions options, Health& health);

  /// A Heartbeat sample received at clock time `now_ns` (0: the clock is not valid yet).
  void OnHeartbeat(const msg::Heartbeat& h, int64_t now_ns);
  void OnVehicleState(const msg::VehicleState& v, int64_t now_ns);

  /// Aircraft use their own VehicleState; the ground station (or an aircraft before telemetry)
  /// its configured position.
  Eigen::Vector3d Position() const { return have_state_ ? state_position_ : o_.static_position; }
  const std::map<uint32_t, mesh::DeliveryTracker>& links() const { return links_; }
  const mesh::LinkObservations& observations() const { return observations_; }

  /// Whether `node`'s heartbeats must have come over the direct link, whatever the link model:
  /// no chain of the nodes heard within window_s of `now_ns` joins it to this node with every hop
  /// shorter than the direct distance. A relayed route delivers better than the direct link only
  /// if each of its hops is shorter (delivery falls with distance, and a route delivers at most
  /// what its worst hop does), and the mesh routes by delivery. Only such heartbeats are
  /// observations of the link model (docs/operations.md, "Link-model fit"). False for a node
  /// never heard.
  bool CertainlyDirect(uint32_t node, int64_t now_ns) const;

 private:
  LinkmonOptions o_;
  Health& health_;
  bool have_state_ = false;
  Eigen::Vector3d state_position_ = Eigen::Vector3d::Zero();
  std::map<uint32_t, mesh::DeliveryTracker> links_;
  struct Heard {
    Eigen::Vector3d position;
    int64_t at_ns = 0;
    bool direct = false;  // its last heartbeat was certainly direct
  };
  std::map<uint32_t, Heard> heard_;  // every node's last heartbeat position
  mesh::LinkObservations observations_;
};

}  // namespace meshsense::linkmon
