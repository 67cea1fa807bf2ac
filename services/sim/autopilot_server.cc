#include "services/sim/autopilot_server.h"

#include <cmath>

namespace meshsense::sim {

namespace mav = protocol::mavlink;
namespace can = protocol::can;

mav::Heartbeat Px4Heartbeat(ApState state) {
  mav::Heartbeat hb;
  hb.type = mav::kMavTypeFixedWing;
  hb.autopilot = mav::kMavAutopilotPx4;
  hb.base_mode = mav::kModeFlagCustomModeEnabled | mav::kModeFlagSafetyArmed |
                 mav::kModeFlagStabilizeEnabled | mav::kModeFlagGuidedEnabled |
                 mav::kModeFlagAutoEnabled;
  hb.system_status = mav::kMavStateActive;
  switch (state) {
    case ApState::kCruise:
      hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoMission);
      break;
    case ApState::kOffboard:
      hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainOffboard);
      break;
    case ApState::kLoiter:
      hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoLoiter);
      break;
    case ApState::kFailsafe:
      hb.custom_mode = mav::Px4CustomMode(mav::kPx4MainAuto, mav::kPx4AutoLoiter);
      hb.system_status = mav::kMavStateCritical;
      break;
  }
  return hb;
}

// ---- MAVLink ----------------------------------------------------------------------------------

MavlinkAutopilotServer::MavlinkAutopilotServer(EmulatedAutopilot& ap,
                                               const protocol::LocalFrame& frame, uint8_t sysid,
                                               int64_t boot_ns)
    : ap_(ap), frame_(frame), sysid_(sysid), boot_ns_(boot_ns), encoder_(sysid, 1) {}

uint32_t MavlinkAutopilotServer::BootMs(int64_t now_ns) const {
  return static_cast<uint32_t>((now_ns - boot_ns_) / 1'000'000);
}

void MavlinkAutopilotServer::Feed(const uint8_t* data, size_t n, int64_t now_ns,
                                  std::vector<uint8_t>* out) {
  parser_.Feed(data, n, [&](const mav::Frame& f) { OnFrame(f, now_ns, out); });
}

void MavlinkAutopilotServer::OnFrame(const mav::Frame& f, int64_t now_ns,
                                     std::vector<uint8_t>* out) {
  switch (f.msgid) {
    case mav::Heartbeat::kId:
      ++gateway_heartbeats_;
      return;
    case mav::SetAttitudeTarget::kId: {
      const auto m = f.As<mav::SetAttitudeTarget>();
      if (m.target_system != sysid_ && m.target_system != 0) return;
      if (!(m.type_mask & mav::kAttIgnoreAttitude)) {
        double roll, pitch, yaw;
        const bool finite = std::isfinite(m.q[0]) && std::isfinite(m.q[1]) &&
                            std::isfinite(m.q[2]) && std::isfinite(m.q[3]);
        const double norm =
            std::sqrt(m.q[0] * m.q[0] + m.q[1] * m.q[1] + m.q[2] * m.q[2] + m.q[3] * m.q[3]);
        if (!finite || std::abs(norm - 1.0) > 1e-3) {
          ap_.SetBank(std::nan(""), now_ns);  // refused and counted
          return;
        }
        mav::EulerFromQuaternion(m.q, &roll, &pitch, &yaw);
        ap_.SetBank(roll, now_ns);
      } else if (!(m.type_mask & mav::kAttIgnoreYawRate)) {
        ap_.SetTurnRate(m.body_yaw_rate, now_ns);
      }
      return;
    }
    case mav::CommandLong::kId: {
      const auto c = f.As<mav::CommandLong>();
      if (c.target_system != sysid_ && c.target_system != 0) return;
      ++commands_;
      uint8_t result = mav::kResultUnsupported;
      switch (c.command) {
        case mav::kCmdDoSetMode: {
          const uint8_t main = static_cast<uint8_t>(c.param2);
          if (!(static_cast<int>(c.param1) & mav::kModeFlagCustomModeEnabled)) {
            result = mav::kResultDenied;
          } else if (main == mav::kPx4MainOffboard) {
            result = ap_.RequestOffboard(now_ns) ? mav::kResultAccepted
                                                 : mav::kResultTemporarilyRejected;
          } else if (main == mav::kPx4MainAuto &&
                     static_cast<uint8_t>(c.param3) == mav::kPx4AutoLoiter) {
            const auto& p = ap_.pose();
            result = ap_.Loiter(p.x_m, p.y_m, ap_.altitude_m(), 0, true, now_ns)
                         ? mav::kResultAccepted
                         : mav::kResultFailed;
          } else {
            result = mav::kResultUnsupported;
          }
          break;
        }
        case mav::kCmdDoReposition:
        case mav::kCmdNavLoiterUnlim: {
          const auto& p = ap_.pose();
          double x = p.x_m, y = p.y_m, alt = ap_.altitude_m();
          if (std::isfinite(c.param5) && std::isfinite(c.param6) &&
              !(c.param5 == 0 && c.param6 == 0)) {
            const double a = std::isfinite(c.param7) ? c.param7 : frame_.origin().alt_m + alt;
            const protocol::LocalPoint l = frame_.ToLocal({c.param5, c.param6, a});
            x = l.x_m;
            y = l.y_m;
            alt = l.z_m;
          }
          double radius;
          bool clockwise;
          if (c.command == mav::kCmdDoReposition) {
            radius = c.param3;
            clockwise = !(std::isfinite(c.param4) && c.param4 == 1.0f);
          } else {  // NAV_LOITER_UNLIM: param3 radius, negative counter-clockwise
            radius = std::abs(c.param3);
            clockwise = !(c.param3 < 0);
          }
          result = ap_.Loiter(x, y, alt, radius, clockwise, now_ns) ? mav::kResultAccepted
                                                                    : mav::kResultDenied;
          break;
        }
        default:
          break;
      }
      mav::CommandAck ack;
      ack.command = c.command;
      ack.result = result;
      ack.target_system = f.sysid;
      ack.target_component = f.compid;
      encoder_.Encode(ack, out);
      return;
    }
    default:
      return;
  }
}

void MavlinkAutopilotServer::Telemetry(int64_t now_ns, bool heartbeat, std::vector<uint8_t>* out) {
  if (heartbeat) encoder_.Encode(Px4Heartbeat(ap_.state()), out);
  const auto& p = ap_.pose();
  const double v = ap_.airspeed_mps(), w = ap_.turn_rate_rps(), roll = ap_.bank_rad();
  const double vn = v * std::cos(p.psi_rad), ve = v * std::sin(p.psi_rad);
  const protocol::Geodetic g = frame_.ToGeodetic({p.x_m, p.y_m, ap_.altitude_m()});
  mav::GlobalPositionInt gp;
  gp.time_boot_ms = BootMs(now_ns);
  gp.lat = static_cast<int32_t>(std::lround(g.lat_deg * 1e7));
  gp.lon = static_cast<int32_t>(std::lround(g.lon_deg * 1e7));
  gp.alt = static_cast<int32_t>(std::lround(g.alt_m * 1e3));
  gp.relative_alt = static_cast<int32_t>(std::lround(ap_.altitude_m() * 1e3));
  gp.vx = static_cast<int16_t>(std::lround(vn * 100));
  gp.vy = static_cast<int16_t>(std::lround(ve * 100));
  gp.vz = 0;
  double hdg = std::fmod(p.psi_rad * 180.0 / M_PI, 360.0);
  if (hdg < 0) hdg += 360.0;
  gp.hdg = static_cast<uint16_t>(std::lround(hdg * 100)) % 36000;
  encoder_.Encode(gp, out);
  mav::LocalPositionNed lp;
  lp.time_boot_ms = gp.time_boot_ms;
  lp.x = static_cast<float>(p.x_m);
  lp.y = static_cast<float>(p.y_m);
  lp.z = static_cast<float>(-ap_.altitude_m());
  lp.vx = static_cast<float>(vn);
  lp.vy = static_cast<float>(ve);
  encoder_.Encode(lp, out);
  mav::Attitude at;
  at.time_boot_ms = gp.time_boot_ms;
  at.roll = static_cast<float>(roll);
  at.yaw = static_cast<float>(p.psi_rad);
  // Coordinated turn, level: body rates q = w sin(roll), r = w cos(roll).
  at.pitchspeed = static_cast<float>(w * std::sin(roll));
  at.yawspeed = static_cast<float>(w * std::cos(roll));
  encoder_.Encode(at, out);
  mav::VfrHud hud;
  hud.airspeed = static_cast<float>(v);
  hud.groundspeed = static_cast<float>(v);
  hud.alt = static_cast<float>(g.alt_m);
  hud.heading = static_cast<int16_t>(std::lround(hdg)) % 360;
  hud.throttle = 50;
  encoder_.Encode(hud, out);
}

// ---- CAN --------------------------------------------------------------------------------------

CanAutopilotServer::CanAutopilotServer(EmulatedAutopilot& ap, const protocol::LocalFrame& frame,
                                       uint8_t vehicle, int64_t boot_ns)
    : ap_(ap), frame_(frame), vehicle_(vehicle), boot_ns_(boot_ns) {}

void CanAutopilotServer::Reset() {
  center_.reset();
  have_seq_ = false;
}

can::Mode CanAutopilotServer::Mode() const {
  switch (ap_.state()) {
    case ApState::kCruise:
      return can::Mode::kOwn;
    case ApState::kOffboard:
      return can::Mode::kOffboard;
    case ApState::kLoiter:
      return can::Mode::kLoiter;
    case ApState::kFailsafe:
      return can::Mode::kFailsafe;
  }
  return can::Mode::kOwn;
}

void CanAutopilotServer::NoteSeq(uint8_t seq) {
  if (have_seq_) seq_gaps_ += static_cast<uint8_t>(seq - last_command_seq_ - 1);
  last_command_seq_ = seq;
  have_seq_ = true;
}

void CanAutopilotServer::Ack(uint8_t seq, can::Msg cmd, uint8_t result,
                             std::vector<can::CanFrame>* out) {
  out->push_back(can::Encode(can::ApAck{seq, cmd, result, Mode()}, vehicle_));
}

void CanAutopilotServer::OnFrame(const can::CanFrame& f, int64_t now_ns,
                                 std::vector<can::CanFrame>* out) {
  const can::Decoded d = can::Decode(f, vehicle_);
  if (d.error != can::DecodeError::kNone) {
    ++decode_errors_;
    return;
  }
  if (std::get_if<can::CcStatus>(&d.message)) {
    ++gateway_status_;
  } else if (const auto* tr = std::get_if<can::CcTurnRate>(&d.message)) {
    NoteSeq(tr->seq);
    ap_.SetTurnRate(tr->turn_rate_rps, now_ns);
  } else if (const auto* c = std::get_if<can::CcLoiterCenter>(&d.message)) {
    center_ = *c;
  } else if (const auto* l = std::get_if<can::CcLoiter>(&d.message)) {
    NoteSeq(l->seq);
    if (!center_ || can::CenterCheck(*center_) != l->center_check) {
      ++center_mismatches_;
      Ack(l->seq, can::Msg::kCcLoiter, can::kFailed, out);
      return;
    }
    const protocol::LocalPoint p =
        frame_.ToLocal({center_->lat_deg, center_->lon_deg, frame_.origin().alt_m});
    const bool ok =
        ap_.Loiter(p.x_m, p.y_m, l->rel_alt_m, l->radius_m, !l->counter_clockwise, now_ns);
    Ack(l->seq, can::Msg::kCcLoiter, ok ? can::kAccepted : can::kDenied, out);
  } else if (const auto* m = std::get_if<can::CcSetMode>(&d.message)) {
    NoteSeq(m->seq);
    const bool ok = ap_.RequestOffboard(now_ns);
    Ack(m->seq, can::Msg::kCcSetMode, ok ? can::kAccepted : can::kTemporarilyRejected, out);
  } else {
    ++decode_errors_;  // autopilot frames on our own input: not for us
  }
}

void CanAutopilotServer::Telemetry(int64_t now_ns, bool status, std::vector<can::CanFrame>* out) {
  if (status) {
    can::ApStatus s;
    s.mode = Mode();
    s.armed = true;
    s.failsafe = ap_.state() == ApState::kFailsafe;
    s.setpoint_valid = ap_.setpoint_valid(now_ns);
    s.seq = status_seq_++;
    s.last_command_seq = last_command_seq_;
    s.uptime_ms = static_cast<uint32_t>((now_ns - boot_ns_) / 1'000'000);
    out->push_back(can::Encode(s, vehicle_));
  }
  const auto& p = ap_.pose();
  const protocol::Geodetic g = frame_.ToGeodetic({p.x_m, p.y_m, ap_.altitude_m()});
  out->push_back(can::Encode(
      can::ApAltSpeed{ap_.altitude_m(), ap_.airspeed_mps(), ap_.airspeed_mps(), 0.0}, vehicle_));
  out->push_back(can::Encode(can::ApPosition{g.lat_deg, g.lon_deg}, vehicle_));
  out->push_back(
      can::Encode(can::ApAttitude{ap_.bank_rad(), 0.0, p.psi_rad, ap_.turn_rate_rps()}, vehicle_));
}

}  // namespace meshsense::sim
