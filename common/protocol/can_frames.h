#pragma once
/// The meshsense CAN frame set between the companion computer (gateway) and the autopilot:
/// classic CAN 2.0A data frames, 11-bit identifiers `id = (message << 5) | vehicle` (message
/// 1..63, vehicle 1..31), little-endian fixed-point payloads. docs/can.md is the reference; this
/// file is its implementation. Pure: a CanFrame here is a plain struct (the I/O layer converts to
/// and from Linux's struct can_frame).

#include <array>
#include <cstdint>
#include <string>
#include <variant>

namespace meshsense::protocol::can {

struct CanFrame {
  uint32_t id = 0;  ///< 11-bit (or 29-bit when extended)
  bool extended = false;
  bool rtr = false;
  bool error = false;
  uint8_t dlc = 0;
  std::array<uint8_t, 8> data{};
};

inline constexpr uint32_t kVehicleMask = 0x1F;
inline constexpr uint32_t kStandardIdMask = 0x7FF;
inline constexpr uint8_t kMaxVehicle = 31;

enum class Msg : uint8_t {
  // autopilot -> companion
  kApStatus = 0x01,    ///< 1 Hz
  kApPosition = 0x02,  ///< telemetry rate
  kApAltSpeed = 0x03,
  kApAttitude = 0x04,
  kApAck = 0x05,  ///< answers CC_LOITER and CC_SET_MODE
  // companion -> autopilot
  kCcStatus = 0x10,        ///< 1 Hz
  kCcTurnRate = 0x11,      ///< setpoint stream (10 Hz)
  kCcLoiterCenter = 0x12,  ///< precedes CC_LOITER
  kCcLoiter = 0x13,
  kCcSetMode = 0x14,
};

constexpr uint32_t CanId(Msg m, uint8_t vehicle) {
  return (static_cast<uint32_t>(m) << 5) | (vehicle & kVehicleMask);
}

/// Autopilot mode on the bus.
enum class Mode : uint8_t { kOwn = 0, kOffboard = 1, kLoiter = 2, kFailsafe = 3, kManual = 4 };
inline constexpr uint8_t kMaxMode = 4;

/// Command results in AP_ACK.
enum : uint8_t {
  kAccepted = 0,
  kTemporarilyRejected = 1,
  kDenied = 2,
  kUnsupported = 3,
  kFailed = 4,
};

struct ApStatus {
  Mode mode = Mode::kOwn;
  bool armed = false;
  bool failsafe = false;
  bool setpoint_valid = false;  ///< a valid setpoint arrived within the offboard timeout
  uint8_t seq = 0;              ///< status frame counter
  uint8_t last_command_seq = 0;
  uint32_t uptime_ms = 0;
};
struct ApPosition {
  double lat_deg = 0, lon_deg = 0;  ///< 1e-7 deg
};
struct ApAltSpeed {
  double rel_alt_m = 0;        ///< 0.1 m, height above the origin
  double airspeed_mps = 0;     ///< 0.01 m/s
  double groundspeed_mps = 0;  ///< 0.01 m/s
  double climb_mps = 0;        ///< 0.01 m/s
};
struct ApAttitude {
  double roll_rad = 0, pitch_rad = 0;  ///< 1e-4 rad
  double heading_rad = 0;              ///< 1e-4 rad in [0, 2 pi)
  double turn_rate_rps = 0;            ///< heading rate, 1e-4 rad/s, positive to the right
};
struct ApAck {
  uint8_t seq = 0;  ///< sequence number of the acknowledged command
  Msg command = Msg::kCcLoiter;
  uint8_t result = kAccepted;
  Mode mode = Mode::kOwn;  ///< mode after the command
};
struct CcStatus {
  uint8_t state = 0;  ///< 0 idle, 1 flying a plan, 2 loiter commanded
  uint8_t seq = 0;
  uint16_t plan_epoch = 0;  ///< low 16 bits
};
struct CcTurnRate {
  uint8_t seq = 0;
  double turn_rate_rps = 0;  ///< 1e-4 rad/s
  double bank_rad = 0;       ///< coordinated-turn bank, 1e-4 rad
  double airspeed_mps = 0;   ///< 0.01 m/s
};
struct CcLoiterCenter {
  double lat_deg = 0, lon_deg = 0;
};
struct CcLoiter {
  uint8_t seq = 0;
  bool counter_clockwise = false;
  double radius_m = 0;        ///< 0.1 m, > 0
  double rel_alt_m = 0;       ///< 0.1 m
  uint16_t center_check = 0;  ///< CenterCheck() of the CC_LOITER_CENTER it belongs to
};
struct CcSetMode {
  uint8_t seq = 0;
  Mode mode = Mode::kOffboard;
};

using Message = std::variant<ApStatus, ApPosition, ApAltSpeed, ApAttitude, ApAck, CcStatus,
                             CcTurnRate, CcLoiterCenter, CcLoiter, CcSetMode>;

CanFrame Encode(const ApStatus& m, uint8_t vehicle);
CanFrame Encode(const ApPosition& m, uint8_t vehicle);
CanFrame Encode(const ApAltSpeed& m, uint8_t vehicle);
CanFrame Encode(const ApAttitude& m, uint8_t vehicle);
CanFrame Encode(const ApAck& m, uint8_t vehicle);
CanFrame Encode(const CcStatus& m, uint8_t vehicle);
CanFrame Encode(const CcTurnRate& m, uint8_t vehicle);
CanFrame Encode(const CcLoiterCenter& m, uint8_t vehicle);
CanFrame Encode(const CcLoiter& m, uint8_t vehicle);
CanFrame Encode(const CcSetMode& m, uint8_t vehicle);
CanFrame Encode(const Message& m, uint8_t vehicle);

/// CRC-16/X.25 of the CC_LOITER_CENTER payload, which CC_LOITER carries to bind the two frames.
uint16_t CenterCheck(const CcLoiterCenter& c);

enum class DecodeError : uint8_t {
  kNone,
  kExtended,      ///< 29-bit identifier: not ours
  kRtr,           ///< remote request
  kErrorFrame,    ///< error frame
  kOtherVehicle,  ///< for another vehicle (normally filtered before)
  kUnknownId,
  kWrongDlc,
  kOutOfRange,  ///< a field outside its defined range
};
const char* ErrorName(DecodeError e);
inline constexpr int kDecodeErrorKinds = 8;

struct Decoded {
  DecodeError error = DecodeError::kNone;
  Message message;
};
/// Decodes one frame addressed to `vehicle`.
Decoded Decode(const CanFrame& f, uint8_t vehicle);

/// candump-style text of a frame ("123#0102AB", "1ABCDEF0#..", "123#R") and back (false on a
/// malformed line). For corpora and logs.
std::string ToText(const CanFrame& f);
bool FromText(const std::string& text, CanFrame* f);

}  // namespace meshsense::protocol::can
