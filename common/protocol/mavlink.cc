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

// Each message's wire layout, once: (offset, field) in MAVLink's order, extensions last. Pack and
// Unpack both walk it (PackFields, UnpackFields below), so the two can never disagree.

namespace {

template <class V>
void Layout(Heartbeat& m, V&& v) {
  v(0, m.custom_mode);
  v(4, m.type);
  v(5, m.autopilot);
  v(6, m.base_mode);
  v(7, m.system_status);
  v(8, m.mavlink_version);
}

template <class V>
void Layout(Attitude& m, V&& v) {
  v(0, m.time_boot_ms);
  v(4, m.roll);
  v(8, m.pitch);
  v(12, m.yaw);
  v(16, m.rollspeed);
  v(20, m.pitchspeed);
  v(24, m.yawspeed);
}

template <class V>
void Layout(LocalPositionNed& m, V&& v) {
  v(0, m.time_boot_ms);
  v(4, m.x);
  v(8, m.y);
  v(12, m.z);
  v(16, m.vx);
  v(20, m.vy);
  v(24, m.vz);
}

template <class V>
void Layout(GlobalPositionInt& m, V&& v) {
  v(0, m.time_boot_ms);
  v(4, m.lat);
  v(8, m.lon);
  v(12, m.alt);
  v(16, m.relative_alt);
  v(20, m.vx);
  v(22, m.vy);
  v(24, m.vz);
  v(26, m.hdg);
}

template <class V>
void Layout(VfrHud& m, V&& v) {
  v(0, m.airspeed);
  v(4, m.groundspeed);
  v(8, m.alt);
  v(12, m.climb);
  v(16, m.heading);
  v(18, m.throttle);
}

template <class V>
void Layout(CommandLong& m, V&& v) {
  v(0, m.param1);
  v(4, m.param2);
  v(8, m.param3);
  v(12, m.param4);
  v(16, m.param5);
  v(20, m.param6);
  v(24, m.param7);
  v(28, m.command);
  v(30, m.target_system);
  v(31, m.target_component);
  v(32, m.confirmation);
}

template <class V>
void Layout(CommandAck& m, V&& v) {
  v(0, m.command);
  v(2, m.result);
  v(3, m.progress);
  v(4, m.result_param2);
  v(8, m.target_system);
  v(9, m.target_component);
}

template <class V>
void Layout(SetAttitudeTarget& m, V&& v) {
  v(0, m.time_boot_ms);
  v(4, m.q);
  v(20, m.body_roll_rate);
  v(24, m.body_pitch_rate);
  v(28, m.body_yaw_rate);
  v(32, m.thrust);
  v(36, m.target_system);
  v(37, m.target_component);
  v(38, m.type_mask);
  v(39, m.thrust_body);
}

template <class M>
void PackFields(const M& m, uint8_t* p) {
  // Layout takes the message by reference to write it too; packing only reads it.
  Layout(const_cast<M&>(m), [p](int offset, const auto& field) { Put(p + offset, field); });
}
template <class M>
M UnpackFields(const uint8_t* p) {
  M m;
  Layout(m, [p](int offset, auto& field) { Get(p + offset, field); });
  return m;
}

}  // namespace

#define MESHSENSE_MAVLINK_CODEC(M)                         \
  void M::Pack(uint8_t* p) const { PackFields(*this, p); } \
  M M::Unpack(const uint8_t* p) { return UnpackFields<M>(p); }

MESHSENSE_MAVLINK_CODEC(Heartbeat)
MESHSENSE_MAVLINK_CODEC(Attitude)
MESHSENSE_MAVLINK_CODEC(LocalPositionNed)
MESHSENSE_MAVLINK_CODEC(GlobalPositionInt)
MESHSENSE_MAVLINK_CODEC(VfrHud)
MESHSENSE_MAVLINK_CODEC(CommandLong)
MESHSENSE_MAVLINK_CODEC(CommandAck)
MESHSENSE_MAVLINK_CODEC(SetAttitudeTarget)
#undef MESHSENSE_MAVLINK_CODEC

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
