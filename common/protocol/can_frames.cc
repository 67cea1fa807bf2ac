#include "common/protocol/can_frames.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "common/protocol/bytes.h"
#include "common/protocol/mavlink.h"

namespace meshsense::protocol::can {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kHalfPi = 1.5707963267948966;

/// round(v / step) clamped to [lo, hi]; NaN encodes as 0 (callers validate before encoding).
int64_t Q(double v, double step, int64_t lo, int64_t hi) {
  if (!std::isfinite(v)) return 0;
  const double r = std::round(v / step);
  if (r < static_cast<double>(lo)) return lo;
  if (r > static_cast<double>(hi)) return hi;
  return static_cast<int64_t>(r);
}
int16_t QI16(double v, double step) { return static_cast<int16_t>(Q(v, step, -32767, 32767)); }
uint16_t QU16(double v, double step) { return static_cast<uint16_t>(Q(v, step, 0, 65535)); }
int32_t QDeg(double deg) { return static_cast<int32_t>(Q(deg, 1e-7, -1800000000, 1800000000)); }

CanFrame Make(Msg m, uint8_t vehicle, uint8_t dlc) {
  CanFrame f;
  f.id = CanId(m, vehicle);
  f.dlc = dlc;
  return f;
}

uint8_t DlcOf(Msg m) {
  switch (m) {
    case Msg::kApStatus:
    case Msg::kApPosition:
    case Msg::kApAltSpeed:
    case Msg::kApAttitude:
    case Msg::kCcTurnRate:
    case Msg::kCcLoiterCenter:
    case Msg::kCcLoiter:
      return 8;
    case Msg::kApAck:
    case Msg::kCcStatus:
      return 4;
    case Msg::kCcSetMode:
      return 2;
  }
  return 0;
}

bool KnownMsg(uint32_t m) {
  switch (m) {
    case 0x01:
    case 0x02:
    case 0x03:
    case 0x04:
    case 0x05:
    case 0x10:
    case 0x11:
    case 0x12:
    case 0x13:
    case 0x14:
      return true;
    default:
      return false;
  }
}

}  // namespace

CanFrame Encode(const ApStatus& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kApStatus, vehicle, 8);
  f.data[0] = static_cast<uint8_t>(m.mode);
  f.data[1] =
      static_cast<uint8_t>((m.armed ? 1 : 0) | (m.failsafe ? 2 : 0) | (m.setpoint_valid ? 4 : 0));
  f.data[2] = m.seq;
  f.data[3] = m.last_command_seq;
  PutU32(&f.data[4], m.uptime_ms);
  return f;
}
CanFrame Encode(const ApPosition& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kApPosition, vehicle, 8);
  PutI32(&f.data[0], QDeg(m.lat_deg));
  PutI32(&f.data[4], QDeg(m.lon_deg));
  return f;
}
CanFrame Encode(const ApAltSpeed& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kApAltSpeed, vehicle, 8);
  PutI16(&f.data[0], QI16(m.rel_alt_m, 0.1));
  PutU16(&f.data[2], QU16(m.airspeed_mps, 0.01));
  PutU16(&f.data[4], QU16(m.groundspeed_mps, 0.01));
  PutI16(&f.data[6], QI16(m.climb_mps, 0.01));
  return f;
}
CanFrame Encode(const ApAttitude& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kApAttitude, vehicle, 8);
  PutI16(&f.data[0], QI16(m.roll_rad, 1e-4));
  PutI16(&f.data[2], QI16(m.pitch_rad, 1e-4));
  double h = std::fmod(m.heading_rad, kTwoPi);
  if (h < 0) h += kTwoPi;
  uint16_t hq = QU16(h, 1e-4);
  if (hq >= 62832) hq = 0;  // 2 pi rounds to a full turn
  PutU16(&f.data[4], hq);
  PutI16(&f.data[6], QI16(m.turn_rate_rps, 1e-4));
  return f;
}
CanFrame Encode(const ApAck& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kApAck, vehicle, 4);
  f.data[0] = m.seq;
  f.data[1] = static_cast<uint8_t>(m.command);
  f.data[2] = m.result;
  f.data[3] = static_cast<uint8_t>(m.mode);
  return f;
}
CanFrame Encode(const CcStatus& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kCcStatus, vehicle, 4);
  f.data[0] = m.state;
  f.data[1] = m.seq;
  PutU16(&f.data[2], m.plan_epoch);
  return f;
}
CanFrame Encode(const CcTurnRate& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kCcTurnRate, vehicle, 8);
  f.data[0] = m.seq;
  f.data[1] = 0;
  PutI16(&f.data[2], QI16(m.turn_rate_rps, 1e-4));
  PutI16(&f.data[4], QI16(m.bank_rad, 1e-4));
  PutU16(&f.data[6], QU16(m.airspeed_mps, 0.01));
  return f;
}
CanFrame Encode(const CcLoiterCenter& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kCcLoiterCenter, vehicle, 8);
  PutI32(&f.data[0], QDeg(m.lat_deg));
  PutI32(&f.data[4], QDeg(m.lon_deg));
  return f;
}
CanFrame Encode(const CcLoiter& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kCcLoiter, vehicle, 8);
  f.data[0] = m.seq;
  f.data[1] = m.counter_clockwise ? 1 : 0;
  PutU16(&f.data[2], QU16(m.radius_m, 0.1));
  PutI16(&f.data[4], QI16(m.rel_alt_m, 0.1));
  PutU16(&f.data[6], m.center_check);
  return f;
}
CanFrame Encode(const CcSetMode& m, uint8_t vehicle) {
  CanFrame f = Make(Msg::kCcSetMode, vehicle, 2);
  f.data[0] = m.seq;
  f.data[1] = static_cast<uint8_t>(m.mode);
  return f;
}
CanFrame Encode(const Message& m, uint8_t vehicle) {
  return std::visit([vehicle](const auto& x) { return Encode(x, vehicle); }, m);
}

uint16_t CenterCheck(const CcLoiterCenter& c) {
  const CanFrame f = Encode(c, 1);
  return mavlink::Crc(f.data.data(), 8);
}

const char* ErrorName(DecodeError e) {
  switch (e) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kExtended:
      return "extended_id";
    case DecodeError::kRtr:
      return "rtr";
    case DecodeError::kErrorFrame:
      return "error_frame";
    case DecodeError::kOtherVehicle:
      return "other_vehicle";
    case DecodeError::kUnknownId:
      return "unknown_id";
    case DecodeError::kWrongDlc:
      return "wrong_dlc";
    case DecodeError::kOutOfRange:
      return "out_of_range";
  }
  return "?";
}

Decoded Decode(const CanFrame& f, uint8_t vehicle) {
  Decoded d;
  auto fail = [&](DecodeError e) {
    d.error = e;
    return d;
  };
  if (f.error) return fail(DecodeError::kErrorFrame);
  if (f.extended) return fail(DecodeError::kExtended);
  if (f.rtr) return fail(DecodeError::kRtr);
  if (f.id > kStandardIdMask) return fail(DecodeError::kUnknownId);
  const uint32_t msg = f.id >> 5;
  if (!KnownMsg(msg)) return fail(DecodeError::kUnknownId);
  if ((f.id & kVehicleMask) != (vehicle & kVehicleMask)) return fail(DecodeError::kOtherVehicle);
  const Msg m = static_cast<Msg>(msg);
  if (f.dlc != DlcOf(m)) return fail(DecodeError::kWrongDlc);
  const uint8_t* p = f.data.data();
  auto mode_ok = [](uint8_t v) { return v <= kMaxMode; };
  auto deg_ok = [](int32_t lat, int32_t lon) {
    return lat >= -900000000 && lat <= 900000000 && lon >= -1800000000 && lon <= 1800000000;
  };
  switch (m) {
    case Msg::kApStatus: {
      if (!mode_ok(p[0]) || (p[1] & ~0x07)) return fail(DecodeError::kOutOfRange);
      ApStatus s;
      s.mode = static_cast<Mode>(p[0]);
      s.armed = p[1] & 1;
      s.failsafe = p[1] & 2;
      s.setpoint_valid = p[1] & 4;
      s.seq = p[2];
      s.last_command_seq = p[3];
      s.uptime_ms = GetU32(p + 4);
      d.message = s;
      break;
    }
    case Msg::kApPosition:
    case Msg::kCcLoiterCenter: {
      const int32_t lat = GetI32(p), lon = GetI32(p + 4);
      if (!deg_ok(lat, lon)) return fail(DecodeError::kOutOfRange);
      if (m == Msg::kApPosition)
        d.message = ApPosition{lat * 1e-7, lon * 1e-7};
      else
        d.message = CcLoiterCenter{lat * 1e-7, lon * 1e-7};
      break;
    }
    case Msg::kApAltSpeed: {
      d.message = ApAltSpeed{GetI16(p) * 0.1, GetU16(p + 2) * 0.01, GetU16(p + 4) * 0.01,
                             GetI16(p + 6) * 0.01};
      break;
    }
    case Msg::kApAttitude: {
      const int16_t roll = GetI16(p), pitch = GetI16(p + 2);
      const uint16_t heading = GetU16(p + 4);
      if (std::abs(roll * 1e-4) > 3.1416 || std::abs(pitch * 1e-4) > kHalfPi + 1e-4 ||
          heading > 62831)
        return fail(DecodeError::kOutOfRange);
      d.message = ApAttitude{roll * 1e-4, pitch * 1e-4, heading * 1e-4, GetI16(p + 6) * 1e-4};
      break;
    }
    case Msg::kApAck: {
      const uint8_t cmd = p[1];
      if ((cmd != static_cast<uint8_t>(Msg::kCcLoiter) &&
           cmd != static_cast<uint8_t>(Msg::kCcSetMode)) ||
          p[2] > kFailed || !mode_ok(p[3]))
        return fail(DecodeError::kOutOfRange);
      d.message = ApAck{p[0], static_cast<Msg>(cmd), p[2], static_cast<Mode>(p[3])};
      break;
    }
    case Msg::kCcStatus: {
      if (p[0] > 2) return fail(DecodeError::kOutOfRange);
      d.message = CcStatus{p[0], p[1], GetU16(p + 2)};
      break;
    }
    case Msg::kCcTurnRate: {
      const int16_t bank = GetI16(p + 4);
      if (p[1] != 0 || std::abs(bank * 1e-4) >= kHalfPi) return fail(DecodeError::kOutOfRange);
      d.message = CcTurnRate{p[0], GetI16(p + 2) * 1e-4, bank * 1e-4, GetU16(p + 6) * 0.01};
      break;
    }
    case Msg::kCcLoiter: {
      const uint16_t radius = GetU16(p + 2);
      if ((p[1] & ~0x01) || radius == 0) return fail(DecodeError::kOutOfRange);
      d.message = CcLoiter{p[0], (p[1] & 1) != 0, radius * 0.1, GetI16(p + 4) * 0.1, GetU16(p + 6)};
      break;
    }
    case Msg::kCcSetMode: {
      if (p[1] != static_cast<uint8_t>(Mode::kOffboard)) return fail(DecodeError::kOutOfRange);
      d.message = CcSetMode{p[0], Mode::kOffboard};
      break;
    }
  }
  return d;
}

std::string ToText(const CanFrame& f) {
  char buf[64];
  int n = f.extended ? std::snprintf(buf, sizeof buf, "%08X#", f.id & 0x1FFFFFFF)
                     : std::snprintf(buf, sizeof buf, "%03X#", f.id & kStandardIdMask);
  std::string s(buf, static_cast<size_t>(n));
  if (f.rtr) return s + "R";
  for (int i = 0; i < std::min<int>(f.dlc, 8); ++i) {
    std::snprintf(buf, sizeof buf, "%02X", f.data[static_cast<size_t>(i)]);
    s += buf;
  }
  return s;
}

bool FromText(const std::string& text, CanFrame* out) {
  const size_t hash = text.find('#');
  if (hash == std::string::npos || hash == 0 || hash > 8) return false;
  CanFrame f;
  uint32_t id = 0;
  for (size_t i = 0; i < hash; ++i) {
    const char c = text[i];
    const int v =
        std::isxdigit(static_cast<unsigned char>(c))
            ? (std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : (std::toupper(c) - 'A' + 10))
            : -1;
    if (v < 0) return false;
    id = (id << 4) | static_cast<uint32_t>(v);
  }
  f.extended = hash == 8;
  if (!f.extended && (hash != 3 || id > kStandardIdMask)) return false;
  if (f.extended && id > 0x1FFFFFFF) return false;
  f.id = id;
  const std::string rest = text.substr(hash + 1);
  if (rest == "R") {
    f.rtr = true;
    *out = f;
    return true;
  }
  if (rest.size() % 2 != 0 || rest.size() > 16) return false;
  for (size_t i = 0; i < rest.size(); i += 2) {
    unsigned v = 0;
    if (std::sscanf(rest.c_str() + i, "%2x", &v) != 1 ||
        !std::isxdigit(static_cast<unsigned char>(rest[i])) ||
        !std::isxdigit(static_cast<unsigned char>(rest[i + 1])))
      return false;
    f.data[i / 2] = static_cast<uint8_t>(v);
  }
  f.dlc = static_cast<uint8_t>(rest.size() / 2);
  *out = f;
  return true;
}

}  // namespace meshsense::protocol::can
