#pragma once
/// MAVLink 2 (and v1 on receive) framing, X.25 CRC with CRC_EXTRA, and the few common.xml messages
/// the gateway and the emulated autopilot exchange. Pure: bytes in, bytes out, no I/O.
///
/// Wire format (v2): STX 0xFD, len, incompat_flags, compat_flags, seq, sysid, compid, msgid (24
/// bit, little endian), payload (len bytes, trailing zero bytes truncated), CRC-16/MCRF4XX (X.25)
/// over everything after STX plus the message's CRC_EXTRA byte, 13-byte signature when
/// incompat_flags bit 0 is set. Payload fields are little endian, ordered by type size (largest
/// first), with extension fields appended in declaration order. docs/mavlink.md has the details.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace meshsense::protocol::mavlink {

inline constexpr uint8_t kStxV2 = 0xFD;
inline constexpr uint8_t kStxV1 = 0xFE;
inline constexpr size_t kHeaderLenV2 = 10;  ///< STX .. msgid
inline constexpr size_t kHeaderLenV1 = 6;
inline constexpr size_t kChecksumLen = 2;
inline constexpr size_t kSignatureLen = 13;
inline constexpr size_t kMaxPayloadLen = 255;
inline constexpr size_t kMaxFrameLen = kHeaderLenV2 + kMaxPayloadLen + kChecksumLen + kSignatureLen;
inline constexpr uint8_t kIflagSigned = 0x01;

/// One step of the X.25 CRC (CRC-16/MCRF4XX: poly 0x1021 reflected, init 0xFFFF, no final xor).
uint16_t CrcAccumulate(uint8_t byte, uint16_t crc);
/// CRC of n bytes starting from `crc`.
uint16_t Crc(const uint8_t* data, size_t n, uint16_t crc = 0xFFFF);

// Enumerations (common.xml / minimal.xml) used here.
enum : uint8_t {
  kMavTypeFixedWing = 1,
  kMavTypeGcs = 6,
  kMavTypeOnboardController = 18,
};
enum : uint8_t { kMavAutopilotGeneric = 0, kMavAutopilotPx4 = 12, kMavAutopilotInvalid = 8 };
enum : uint8_t {
  kModeFlagCustomModeEnabled = 1,
  kModeFlagTestEnabled = 2,
  kModeFlagAutoEnabled = 4,
  kModeFlagGuidedEnabled = 8,
  kModeFlagStabilizeEnabled = 16,
  kModeFlagHilEnabled = 32,
  kModeFlagManualInputEnabled = 64,
  kModeFlagSafetyArmed = 128,
};
enum : uint8_t {
  kMavStateUninit = 0,
  kMavStateBoot = 1,
  kMavStateCalibrating = 2,
  kMavStateStandby = 3,
  kMavStateActive = 4,
  kMavStateCritical = 5,
  kMavStateEmergency = 6,
};
enum : uint16_t {
  kCmdNavLoiterUnlim = 17,
  kCmdDoSetMode = 176,
  kCmdDoReposition = 192,
};
enum : uint8_t {
  kResultAccepted = 0,
  kResultTemporarilyRejected = 1,
  kResultDenied = 2,
  kResultUnsupported = 3,
  kResultFailed = 4,
  kResultInProgress = 5,
};
/// MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: switch to a guided/hold mode at the new position.
inline constexpr float kRepositionChangeMode = 1.0f;
/// SET_ATTITUDE_TARGET type_mask bits.
enum : uint8_t {
  kAttIgnoreRollRate = 1,
  kAttIgnorePitchRate = 2,
  kAttIgnoreYawRate = 4,
  kAttIgnoreThrust = 64,
  kAttIgnoreAttitude = 128,
};
inline constexpr uint8_t kMavlinkVersion = 3;

/// PX4's custom_mode: main mode in bits 16..23, sub mode in bits 24..31.
enum : uint8_t {
  kPx4MainManual = 1,
  kPx4MainAltctl = 2,
  kPx4MainPosctl = 3,
  kPx4MainAuto = 4,
  kPx4MainAcro = 5,
  kPx4MainOffboard = 6,
  kPx4MainStabilized = 7,
};
enum : uint8_t { kPx4AutoLoiter = 3, kPx4AutoMission = 4, kPx4AutoRtl = 5 };
constexpr uint32_t Px4CustomMode(uint8_t main_mode, uint8_t sub_mode = 0) {
  return (static_cast<uint32_t>(main_mode) << 16) | (static_cast<uint32_t>(sub_mode) << 24);
}
constexpr uint8_t Px4MainMode(uint32_t custom_mode) { return (custom_mode >> 16) & 0xFF; }
constexpr uint8_t Px4SubMode(uint32_t custom_mode) { return (custom_mode >> 24) & 0xFF; }

// Messages. Each has kId, kCrcExtra, kBaseLen (v1 length, fields without extensions) and kLen
// (with extensions); Pack writes kLen bytes, Unpack reads kLen bytes (zero-extended by the parser).

/// HEARTBEAT (#0).
struct Heartbeat {
  static constexpr uint32_t kId = 0;
  static constexpr uint8_t kCrcExtra = 50, kBaseLen = 9, kLen = 9;
  uint32_t custom_mode = 0;
  uint8_t type = 0, autopilot = 0, base_mode = 0, system_status = 0;
  uint8_t mavlink_version = kMavlinkVersion;
  void Pack(uint8_t* p) const;
  static Heartbeat Unpack(const uint8_t* p);
};

/// ATTITUDE (#30): Euler angles [rad] and body rates [rad/s].
struct Attitude {
  static constexpr uint32_t kId = 30;
  static constexpr uint8_t kCrcExtra = 39, kBaseLen = 28, kLen = 28;
  uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0, rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  void Pack(uint8_t* p) const;
  static Attitude Unpack(const uint8_t* p);
};

/// LOCAL_POSITION_NED (#32): x North, y East, z Down [m], velocities [m/s].
struct LocalPositionNed {
  static constexpr uint32_t kId = 32;
  static constexpr uint8_t kCrcExtra = 185, kBaseLen = 28, kLen = 28;
  uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;
  void Pack(uint8_t* p) const;
  static LocalPositionNed Unpack(const uint8_t* p);
};

/// GLOBAL_POSITION_INT (#33): lat/lon [degE7], alt MSL and relative [mm], velocity NED [cm/s],
/// heading [cdeg] (UINT16_MAX unknown).
struct GlobalPositionInt {
  static constexpr uint32_t kId = 33;
  static constexpr uint8_t kCrcExtra = 104, kBaseLen = 28, kLen = 28;
  uint32_t time_boot_ms = 0;
  int32_t lat = 0, lon = 0, alt = 0, relative_alt = 0;
  int16_t vx = 0, vy = 0, vz = 0;
  uint16_t hdg = 0;
  void Pack(uint8_t* p) const;
  static GlobalPositionInt Unpack(const uint8_t* p);
};

/// VFR_HUD (#74): airspeed, groundspeed [m/s], alt MSL [m], climb [m/s], heading [deg],
/// throttle [%].
struct VfrHud {
  static constexpr uint32_t kId = 74;
  static constexpr uint8_t kCrcExtra = 20, kBaseLen = 20, kLen = 20;
  float airspeed = 0, groundspeed = 0, alt = 0, climb = 0;
  int16_t heading = 0;
  uint16_t throttle = 0;
  void Pack(uint8_t* p) const;
  static VfrHud Unpack(const uint8_t* p);
};

/// COMMAND_LONG (#76).
struct CommandLong {
  static constexpr uint32_t kId = 76;
  static constexpr uint8_t kCrcExtra = 152, kBaseLen = 33, kLen = 33;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0, param5 = 0, param6 = 0, param7 = 0;
  uint16_t command = 0;
  uint8_t target_system = 0, target_component = 0, confirmation = 0;
  void Pack(uint8_t* p) const;
  static CommandLong Unpack(const uint8_t* p);
};

/// COMMAND_ACK (#77), with the v2 extension fields.
struct CommandAck {
  static constexpr uint32_t kId = 77;
  static constexpr uint8_t kCrcExtra = 143, kBaseLen = 3, kLen = 10;
  uint16_t command = 0;
  uint8_t result = 0;
  uint8_t progress = 0;  // extensions from here
  int32_t result_param2 = 0;
  uint8_t target_system = 0, target_component = 0;
  void Pack(uint8_t* p) const;
  static CommandAck Unpack(const uint8_t* p);
};

/// SET_ATTITUDE_TARGET (#82): attitude quaternion (w, x, y, z), body rates [rad/s], thrust
/// [0..1], with the thrust_body extension.
struct SetAttitudeTarget {
  static constexpr uint32_t kId = 82;
  static constexpr uint8_t kCrcExtra = 49, kBaseLen = 39, kLen = 51;
  uint32_t time_boot_ms = 0;
  std::array<float, 4> q{1, 0, 0, 0};
  float body_roll_rate = 0, body_pitch_rate = 0, body_yaw_rate = 0, thrust = 0;
  uint8_t target_system = 0, target_component = 0, type_mask = 0;
  std::array<float, 3> thrust_body{0, 0, 0};  // extension
  void Pack(uint8_t* p) const;
  static SetAttitudeTarget Unpack(const uint8_t* p);
};

/// What the parser knows about a message id.
struct MessageInfo {
  uint32_t id;
  uint8_t crc_extra;
  uint8_t base_len;
  uint8_t len;
  const char* name;
};
/// The messages above; nullptr for any other id.
const MessageInfo* FindMessage(uint32_t msgid);

/// Quaternion (w, x, y, z) of Z-Y-X Euler angles (yaw, pitch, roll) [rad], and back.
std::array<float, 4> QuaternionFromEuler(double roll, double pitch, double yaw);
void EulerFromQuaternion(const std::array<float, 4>& q, double* roll, double* pitch, double* yaw);

/// One decoded frame. `payload` holds `len` received bytes, zero-extended to 255.
struct Frame {
  bool v1 = false;
  bool is_signed = false;
  uint8_t incompat_flags = 0, compat_flags = 0;
  uint8_t seq = 0, sysid = 0, compid = 0;
  uint32_t msgid = 0;
  uint8_t len = 0;
  std::array<uint8_t, kMaxPayloadLen> payload{};
  template <class T>
  T As() const {
    return T::Unpack(payload.data());
  }
};

/// Builds v2 frames from one system/component with a running sequence number.
class Encoder {
 public:
  Encoder(uint8_t system_id, uint8_t component_id) : sysid_(system_id), compid_(component_id) {}
  /// Appends one frame carrying `m` to `out`; returns its length. Trailing zero bytes of the
  /// payload are truncated (at least one byte stays), as MAVLink 2 requires.
  template <class T>
  size_t Encode(const T& m, std::vector<uint8_t>* out) {
    uint8_t payload[T::kLen];
    m.Pack(payload);
    return EncodeRaw(T::kId, T::kCrcExtra, payload, T::kLen, out);
  }
  template <class T>
  std::vector<uint8_t> Encode(const T& m) {
    std::vector<uint8_t> out;
    Encode(m, &out);
    return out;
  }
  /// A frame with an explicit payload (tests and corpus generation).
  size_t EncodeRaw(uint32_t msgid, uint8_t crc_extra, const uint8_t* payload, size_t len,
                   std::vector<uint8_t>* out);
  uint8_t system_id() const { return sysid_; }
  uint8_t component_id() const { return compid_; }
  uint8_t next_seq() const { return seq_; }

 private:
  uint8_t sysid_, compid_;
  uint8_t seq_ = 0;
};

/// Counters of everything the parser met. Bad input is counted and skipped, never fatal.
struct ParserStats {
  uint64_t frames = 0;         ///< valid frames of known messages delivered
  uint64_t v1_frames = 0;      ///< of which MAVLink 1
  uint64_t crc_errors = 0;     ///< known message id, checksum mismatch
  uint64_t unknown_msgid = 0;  ///< well-formed frames of messages we do not decode (skipped)
  uint64_t bad_length = 0;     ///< payload longer than the message allows (or wrong v1 length)
  uint64_t bad_flags = 0;      ///< unsupported incompat_flags
  uint64_t bytes_skipped = 0;  ///< bytes outside any valid frame
  uint64_t seq_gaps = 0;       ///< frames missing by sequence number, per (sysid, compid)
  uint64_t signed_frames = 0;  ///< accepted with the signature unchecked
};

/// Incremental parser for a byte stream (serial) or datagrams (UDP). On any invalid frame it
/// skips one byte and searches for the next start byte, so a false STX in garbage never hides
/// a real frame that follows.
class Parser {
 public:
  /// Feeds bytes; calls on_frame(const Frame&) for every valid frame of a known message.
  template <class F>
  void Feed(const uint8_t* data, size_t n, F&& on_frame) {
    buf_.insert(buf_.end(), data, data + n);
    Frame f;
    while (Next(&f)) on_frame(static_cast<const Frame&>(f));
    Compact();
  }
  /// Drops pending bytes (after a reconnect) and the sequence history.
  void Reset();
  const ParserStats& stats() const { return stats_; }
  /// Bytes held waiting for the rest of a frame.
  size_t pending() const { return buf_.size() - pos_; }

 private:
  bool Next(Frame* out);
  void Compact();
  void Skip(size_t n);
  void NoteSeq(const Frame& f);

  std::vector<uint8_t> buf_;
  size_t pos_ = 0;
  ParserStats stats_;
  std::map<uint16_t, uint8_t> last_seq_;  // (sysid << 8 | compid) -> last seq
};

}  // namespace meshsense::protocol::mavlink
