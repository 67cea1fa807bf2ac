#pragma once
/// The gateway's side of the autopilot link: one interface, two protocols (MAVLink 2 over a
/// serial or UDP ByteChannel; the meshsense CAN frame set over a FrameChannel). A link turns the
/// gateway's few commands into protocol messages and the autopilot's telemetry into events in the
/// local frame (x North, y East, z Up about the mission origin). Not thread-safe: one thread
/// drives a link at a time (the gateway serialises access with a mutex).

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common/autopilot/channel.h"
#include "common/protocol/geodetic.h"
#include "common/protocol/mavlink.h"

namespace meshsense::autopilot {

/// The autopilot's mode as the gateway reports it (mirrors msg::FlightMode).
enum class ApMode : uint8_t { kUnknown, kOffboard, kLoiter, kFailsafe, kManual };
const char* ModeName(ApMode m);

struct ApHeartbeat {
  ApMode mode = ApMode::kUnknown;
  bool armed = false;
};
struct ApPosition {
  protocol::LocalPoint p;
};
struct ApAttitude {
  double roll_rad = 0, pitch_rad = 0;
  double yaw_rad = 0;        ///< heading, North towards East, (-pi, pi]
  double turn_rate_rps = 0;  ///< heading rate, positive to the right
};
struct ApSpeed {
  double airspeed_mps = 0, groundspeed_mps = 0;
};
enum class ApCommand : uint8_t { kLoiter, kOffboard };
struct ApAck {
  ApCommand command = ApCommand::kLoiter;
  bool accepted = false;
  int result = 0;  ///< protocol result code
};
using ApEvent = std::variant<ApHeartbeat, ApPosition, ApAttitude, ApSpeed, ApAck>;

/// A coordinated-turn setpoint.
struct TurnRateSetpoint {
  double turn_rate_rps = 0;  ///< positive to the right
  double bank_rad = 0;       ///< atan(v omega / g)
  double airspeed_mps = 0;
  double heading_rad = 0;  ///< current heading (fills the yaw of an attitude setpoint)
};
/// Orbit a point.
struct LoiterCommand {
  protocol::LocalPoint center;
  double radius_m = 0;
  bool clockwise = true;
};
/// What the gateway is doing, for its own heartbeat.
enum class GatewayActivity : uint8_t { kIdle = 0, kFlyingPlan = 1, kLoiter = 2 };

class AutopilotLink {
 public:
  virtual ~AutopilotLink() = default;
  /// Opens (or re-opens) the transport; false with a reason. Never throws.
  virtual bool Connect(std::string* error) = 0;
  virtual void Disconnect() = 0;
  virtual bool connected() const = 0;
  /// Descriptor to poll for readability (-1 when disconnected).
  virtual int fd() const = 0;
  /// Reads and decodes what arrived, appending events; false when the link broke (the caller
  /// reconnects).
  virtual bool Receive(std::vector<ApEvent>* events) = 0;
  virtual bool SendHeartbeat(GatewayActivity activity, uint32_t plan_epoch) = 0;
  virtual bool SendSetpoint(const TurnRateSetpoint& sp) = 0;
  virtual bool SendLoiter(const LoiterCommand& cmd) = 0;
  virtual bool SendOffboard() = 0;
  /// Protocol counters (malformed input, CRC errors, sequence gaps, send failures, ...).
  virtual std::vector<std::pair<std::string, uint64_t>> Counters() const = 0;
  virtual std::string Describe() const = 0;
};

struct MavlinkLinkOptions {
  uint8_t system_id = 1;       ///< ours (the companion computer shares the vehicle's system id)
  uint8_t component_id = 191;  ///< MAV_COMP_ID_ONBOARD_COMPUTER
  uint8_t target_system = 1;   ///< the autopilot
  uint8_t target_component = 1;
  /// Position from LOCAL_POSITION_NED (the autopilot's origin must be the mission origin)
  /// instead of GLOBAL_POSITION_INT.
  bool local_position = false;
  float thrust = 0.5f;  ///< SET_ATTITUDE_TARGET thrust (the autopilot holds airspeed itself)
};

/// MAVLink 2: HEARTBEAT, telemetry (GLOBAL_POSITION_INT or LOCAL_POSITION_NED, ATTITUDE, VFR_HUD),
/// SET_ATTITUDE_TARGET setpoints, COMMAND_LONG MAV_CMD_DO_REPOSITION (loiter) and
/// MAV_CMD_DO_SET_MODE (PX4 OFFBOARD), COMMAND_ACK.
std::unique_ptr<AutopilotLink> MakeMavlinkLink(std::unique_ptr<ByteChannel> channel,
                                               const MavlinkLinkOptions& options,
                                               const protocol::LocalFrame& frame);
/// The meshsense CAN frame set (docs/can.md) for one vehicle.
std::unique_ptr<AutopilotLink> MakeCanLink(std::unique_ptr<FrameChannel> channel, uint8_t vehicle,
                                           const protocol::LocalFrame& frame);

/// The PX4 mode a heartbeat reports, in our terms (kUnknown for other autopilots).
ApMode ModeFromHeartbeat(const protocol::mavlink::Heartbeat& hb);
/// Heading rate from body rates and attitude: (q sin(roll) + r cos(roll)) / cos(pitch).
double HeadingRate(double roll, double pitch, double q, double r);

}  // namespace meshsense::autopilot
