#include "common/protocol/mavlink.h"

#include <algorithm>
#include <cmath>

#include "common/protocol/bytes.h"

namespace meshsense::protocol::mavlink {

uint16_t CrcAccumulate(uint8_t byte, uint16_t crc) {
  uint8_t tmp = byte ^ static_cast<uint8_t>(crc & 0xFF);
  tmp ^= static_cast<uint8_t>(tmp << 4);
  return static_cast<uint16_t>((crc >> 8) ^ (static_cast<uint16_t>(tmp) << 8) ^
                               (static_cast<uint16_t>(tmp) << 3) ^ (tmp >> 4));
}

uint16_t Crc(const uint8_t* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i) crc = CrcAccumulate(data[i], crc);
  return crc;
}

// ---- messages -------------------------------------------------------------------------------

void Heartbeat::Pack(uint8_t* p) const {
  PutU32(p + 0, custom_mode);
  PutU8(p + 4, type);
  PutU8(p + 5, autopilot);
  PutU8(p + 6, base_mode);
  PutU8(p + 7, system_status);
  PutU8(p + 8, mavlink_version);
}
Heartbeat Heartbeat::Unpack(const uint8_t* p) {
  Heartbeat m;
  m.custom_mode = GetU32(p + 0);
  m.type = GetU8(p + 4);
  m.autopilot = GetU8(p + 5);
  m.base_mode = GetU8(p + 6);
  m.system_status = GetU8(p + 7);
  m.mavlink_version = GetU8(p + 8);
  return m;
}

void Attitude::Pack(uint8_t* p) const {
  PutU32(p + 0, time_boot_ms);
  PutF32(p + 4, roll);
  PutF32(p + 8, pitch);
  PutF32(p + 12, yaw);
  PutF32(p + 16, rollspeed);
  PutF32(p + 20, pitchspeed);
  PutF32(p + 24, yawspeed);
}
Attitude Attitude::Unpack(const uint8_t* p) {
  Attitude m;
  m.time_boot_ms = GetU32(p + 0);
  m.roll = GetF32(p + 4);
  m.pitch = GetF32(p + 8);
  m.yaw = GetF32(p + 12);
  m.rollspeed = GetF32(p + 16);
  m.pitchspeed = GetF32(p + 20);
  m.yawspeed = GetF32(p + 24);
  return m;
}

void LocalPositionNed::Pack(uint8_t* p) const {
  PutU32(p + 0, time_boot_ms);
  PutF32(p + 4, x);
  PutF32(p + 8, y);
  PutF32(p + 12, z);
  PutF32(p + 16, vx);
  PutF32(p + 20, vy);
  PutF32(p + 24, vz);
}
LocalPositionNed LocalPositionNed::Unpack(const uint8_t* p) {
  LocalPositionNed m;
  m.time_boot_ms = GetU32(p + 0);
  m.x = GetF32(p + 4);
  m.y = GetF32(p + 8);
  m.z = GetF32(p + 12);
  m.vx = GetF32(p + 16);
  m.vy = GetF32(p + 20);
  m.vz = GetF32(p + 24);
  return m;
}

void GlobalPositionInt::Pack(uint8_t* p) const {
  PutU32(p + 0, time_boot_ms);
  PutI32(p + 4, lat);
  PutI32(p + 8, lon);
  PutI32(p + 12, alt);
  PutI32(p + 16, relative_alt);
  PutI16(p + 20, vx);
  PutI16(p + 22, vy);
  PutI16(p + 24, vz);
  PutU16(p + 26, hdg);
}
GlobalPositionInt GlobalPositionInt::Unpack(const uint8_t* p) {
  GlobalPositionInt m;
  m.time_boot_ms = GetU32(p + 0);
  m.lat = GetI32(p + 4);
  m.lon = GetI32(p + 8);
  m.alt = GetI32(p + 12);
  m.relative_alt = GetI32(p + 16);
  m.vx = GetI16(p + 20);
  m.vy = GetI16(p + 22);
  m.vz = GetI16(p + 24);
  m.hdg = GetU16(p + 26);
  return m;
}

void VfrHud::Pack(uint8_t* p) const {
  PutF32(p + 0, airspeed);
  PutF32(p + 4, groundspeed);
  PutF32(p + 8, alt);
  PutF32(p + 12, climb);
  PutI16(p + 16, heading);
  PutU16(p + 18, throttle);
}
VfrHud VfrHud::Unpack(const uint8_t* p) {
  VfrHud m;
  m.airspeed = GetF32(p + 0);
  m.groundspeed = GetF32(p + 4);
  m.alt = GetF32(p + 8);
  m.climb = GetF32(p + 12);
  m.heading = GetI16(p + 16);
  m.throttle = GetU16(p + 18);
  return m;
}

void CommandLong::Pack(uint8_t* p) const {
  PutF32(p + 0, param1);
  PutF32(p + 4, param2);
  PutF32(p + 8, param3);
  PutF32(p + 12, param4);
  PutF32(p + 16, param5);
  PutF32(p + 20, param6);
  PutF32(p + 24, param7);
  PutU16(p + 28, command);
  PutU8(p + 30, target_system);
  PutU8(p + 31, target_component);
  PutU8(p + 32, confirmation);
}
CommandLong CommandLong::Unpack(const uint8_t* p) {
  CommandLong m;
  m.param1 = GetF32(p + 0);
  m.param2 = GetF32(p + 4);
  m.param3 = GetF32(p + 8);
  m.param4 = GetF32(p + 12);
  m.param5 = GetF32(p + 16);
  m.param6 = GetF32(p + 20);
  m.param7 = GetF32(p + 24);
  m.command = GetU16(p + 28);
  m.target_system = GetU8(p + 30);
  m.target_component = GetU8(p + 31);
  m.confirmation = GetU8(p + 32);
  return m;
}

void CommandAck::Pack(uint8_t* p) const {
  PutU16(p + 0, command);
  PutU8(p + 2, result);
  PutU8(p + 3, progress);
  PutI32(p + 4, result_param2);
  PutU8(p + 8, target_system);
  PutU8(p + 9, target_component);
}
CommandAck CommandAck::Unpack(const uint8_t* p) {
  CommandAck m;
  m.command = GetU16(p + 0);
  m.result = GetU8(p + 2);
  m.progress = GetU8(p + 3);
  m.result_param2 = GetI32(p + 4);
  m.target_system = GetU8(p + 8);
  m.target_component = GetU8(p + 9);
  return m;
}

void SetAttitudeTarget::Pack(uint8_t* p) const {
  PutU32(p + 0, time_boot_ms);
  for (int i = 0; i < 4; ++i) PutF32(p + 4 + 4 * i, q[i]);
  PutF32(p + 20, body_roll_rate);
  PutF32(p + 24, body_pitch_rate);
  PutF32(p + 28, body_yaw_rate);
  PutF32(p + 32, thrust);
  PutU8(p + 36, target_system);
  PutU8(p + 37, target_component);
  PutU8(p + 38, type_mask);
  for (int i = 0; i < 3; ++i) PutF32(p + 39 + 4 * i, thrust_body[i]);
}
SetAttitudeTarget SetAttitudeTarget::Unpack(const uint8_t* p) {
  SetAttitudeTarget m;
  m.time_boot_ms = GetU32(p + 0);
  for (int i = 0; i < 4; ++i) m.q[i] = GetF32(p + 4 + 4 * i);
  m.body_roll_rate = GetF32(p + 20);
  m.body_pitch_rate = GetF32(p + 24);
  m.body_yaw_rate = GetF32(p + 28);
  m.thrust = GetF32(p + 32);
  m.target_system = GetU8(p + 36);
  m.target_component = GetU8(p + 37);
  m.type_mask = GetU8(p + 38);
  for (int i = 0; i < 3; ++i) m.thrust_body[i] = GetF32(p + 39 + 4 * i);
  return m;
}

namespace {
template <class T>
constexpr MessageInfo Info(const char* name) {
  return {T::kId, T::kCrcExtra, T::kBaseLen, T::kLen, name};
}
constexpr MessageInfo kMessages[] = {
    Info<Heartbeat>("HEARTBEAT"),
    Info<Attitude>("ATTITUDE"),
    Info<LocalPositionNed>("LOCAL_POSITION_NED"),
    Info<GlobalPositionInt>("GLOBAL_POSITION_INT"),
    Info<VfrHud>("VFR_HUD"),
    Info<CommandLong>("COMMAND_LONG"),
    Info<CommandAck>("COMMAND_ACK"),
    Info<SetAttitudeTarget>("SET_ATTITUDE_TARGET"),
};
}  // namespace

const MessageInfo* FindMessage(uint32_t msgid) {
  for (const auto& m : kMessages)
    if (m.id == msgid) return &m;
  return nullptr;
}

std::array<float, 4> QuaternionFromEuler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {static_cast<float>(cr * cp * cy + sr * sp * sy),
          static_cast<float>(sr * cp * cy - cr * sp * sy),
          static_cast<float>(cr * sp * cy + sr * cp * sy),
          static_cast<float>(cr * cp * sy - sr * sp * cy)};
}

void EulerFromQuaternion(const std::array<float, 4>& qf, double* roll, double* pitch, double* yaw) {
  const double w = qf[0], x = qf[1], y = qf[2], z = qf[3];
  *roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  *pitch = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  *yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

// ---- encoder --------------------------------------------------------------------------------

size_t Encoder::EncodeRaw(uint32_t msgid, uint8_t crc_extra, const uint8_t* payload, size_t len,
                          std::vector<uint8_t>* out) {
  len = std::min(len, kMaxPayloadLen);
  while (len > 1 && payload[len - 1] == 0) --len;  // v2 payload truncation
  const size_t start = out->size();
  out->resize(start + kHeaderLenV2 + len + kChecksumLen);
  uint8_t* f = out->data() + start;
  f[0] = kStxV2;
  f[1] = static_cast<uint8_t>(len);
  f[2] = 0;  // incompat_flags: unsigned
  f[3] = 0;  // compat_flags
  f[4] = seq_++;
  f[5] = sysid_;
  f[6] = compid_;
  f[7] = static_cast<uint8_t>(msgid);
  f[8] = static_cast<uint8_t>(msgid >> 8);
  f[9] = static_cast<uint8_t>(msgid >> 16);
  std::copy(payload, payload + len, f + kHeaderLenV2);
  uint16_t crc = Crc(f + 1, kHeaderLenV2 - 1 + len);
  crc = CrcAccumulate(crc_extra, crc);
  PutU16(f + kHeaderLenV2 + len, crc);
  return kHeaderLenV2 + len + kChecksumLen;
}

// ---- parser ---------------------------------------------------------------------------------

void Parser::Reset() {
  buf_.clear();
  pos_ = 0;
  last_seq_.clear();
}

void Parser::Skip(size_t n) {
  stats_.bytes_skipped += n;
  pos_ += n;
}

void Parser::Compact() {
  if (pos_ == 0) return;
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(pos_));
  pos_ = 0;
}

void Parser::NoteSeq(const Frame& f) {
  const uint16_t key = static_cast<uint16_t>((f.sysid << 8) | f.compid);
  auto it = last_seq_.find(key);
  if (it != last_seq_.end()) {
    const uint8_t expected = static_cast<uint8_t>(it->second + 1);
    stats_.seq_gaps += static_cast<uint8_t>(f.seq - expected);
    it->second = f.seq;
  } else {
    last_seq_.emplace(key, f.seq);
  }
}

bool Parser::Next(Frame* out) {
  while (pos_ < buf_.size()) {
    // Find a start byte.
    size_t stx = pos_;
    while (stx < buf_.size() && buf_[stx] != kStxV2 && buf_[stx] != kStxV1) ++stx;
    if (stx > pos_) Skip(stx - pos_);
    if (pos_ >= buf_.size()) return false;
    const uint8_t* b = buf_.data() + pos_;
    const size_t avail = buf_.size() - pos_;

    if (b[0] == kStxV2) {
      if (avail < kHeaderLenV2) return false;
      const uint8_t len = b[1], incompat = b[2];
      if (incompat & ~kIflagSigned) {
        ++stats_.bad_flags;
        Skip(1);
        continue;
      }
      const size_t total =
          kHeaderLenV2 + len + kChecksumLen + ((incompat & kIflagSigned) ? kSignatureLen : 0);
      const uint32_t msgid =
          b[7] | (static_cast<uint32_t>(b[8]) << 8) | (static_cast<uint32_t>(b[9]) << 16);
      const MessageInfo* info = FindMessage(msgid);
      if (info && len > info->len) {
        ++stats_.bad_length;
        Skip(1);
        continue;
      }
      if (!info) {
        // A frame we cannot check (no CRC_EXTRA). Skip it whole only when a start byte follows
        // where it ends (frames come back to back); otherwise it is garbage with a false STX.
        if (avail < total + 1) return false;
        if (b[total] == kStxV2 || b[total] == kStxV1) {
          ++stats_.unknown_msgid;
          pos_ += total;
        } else {
          Skip(1);
        }
        continue;
      }
      if (avail < total) return false;
      uint16_t crc = Crc(b + 1, kHeaderLenV2 - 1 + len);
      crc = CrcAccumulate(info->crc_extra, crc);
      if (crc != GetU16(b + kHeaderLenV2 + len)) {
        ++stats_.crc_errors;
        Skip(1);
        continue;
      }
      out->v1 = false;
      out->is_signed = (incompat & kIflagSigned) != 0;
      out->incompat_flags = incompat;
      out->compat_flags = b[3];
      out->seq = b[4];
      out->sysid = b[5];
      out->compid = b[6];
      out->msgid = msgid;
      out->len = len;
      out->payload.fill(0);
      std::copy(b + kHeaderLenV2, b + kHeaderLenV2 + len, out->payload.begin());
      if (out->is_signed) ++stats_.signed_frames;
      pos_ += total;
      ++stats_.frames;
      NoteSeq(*out);
      return true;
    }

    // MAVLink 1: STX len seq sysid compid msgid payload crc.
    if (avail < kHeaderLenV1) return false;
    const uint8_t len = b[1];
    const MessageInfo* info = FindMessage(b[5]);
    if (info && len != info->base_len) {
      ++stats_.bad_length;
      Skip(1);
      continue;
    }
    const size_t total = kHeaderLenV1 + len + kChecksumLen;
    if (!info) {
      if (avail < total + 1) return false;
      if (b[total] == kStxV2 || b[total] == kStxV1) {
        ++stats_.unknown_msgid;
        pos_ += total;
      } else {
        Skip(1);
      }
      continue;
    }
    if (avail < total) return false;
    uint16_t crc = Crc(b + 1, kHeaderLenV1 - 1 + len);
    crc = CrcAccumulate(info->crc_extra, crc);
    if (crc != GetU16(b + kHeaderLenV1 + len)) {
      ++stats_.crc_errors;
      Skip(1);
      continue;
    }
    out->v1 = true;
    out->is_signed = false;
    out->incompat_flags = out->compat_flags = 0;
    out->seq = b[2];
    out->sysid = b[3];
    out->compid = b[4];
    out->msgid = b[5];
    out->len = len;
    out->payload.fill(0);
    std::copy(b + kHeaderLenV1, b + kHeaderLenV1 + len, out->payload.begin());
    pos_ += total;
    ++stats_.frames;
    ++stats_.v1_frames;
    NoteSeq(*out);
    return true;
  }
  return false;
}

}  // namespace meshsense::protocol::mavlink
