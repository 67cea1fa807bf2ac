#include <cmath>

#include "common/autopilot/autopilot_link.h"
#include "common/util/clock.h"
#include "common/util/units.h"

namespace meshsense::autopilot {

namespace mav = protocol::mavlink;

const char* ModeName(ApMode m) {
  switch (m) {
    case ApMode::kUnknown:
      return "unknown";
    case ApMode::kOffboard:
      return "offboard";
    case ApMode::kLoiter:
      return "loiter";
    case ApMode::kFailsafe:
      return "failsafe";
    case ApMode::kManual:
      return "manual";
  }
  return "?";
}

ApMode ModeFromHeartbeat(const mav::Heartbeat& hb) {
  if (hb.autopilot != mav::kMavAutopilotPx4 || !(hb.base_mode & mav::kModeFlagCustomModeEnabled))
    return ApMode::kUnknown;
  const uint8_t main = mav::Px4MainMode(hb.custom_mode), sub = mav::Px4SubMode(hb.custom_mode);
  switch (main) {
    case mav::kPx4MainOffboard:
      return ApMode::kOffboard;
    case mav::kPx4MainAuto:
      if (sub == mav::kPx4AutoLoiter)
        return hb.system_status == mav::kMavStateCritical ? ApMode::kFailsafe : ApMode::kLoiter;
      return ApMode::kUnknown;
    case mav::kPx4MainManual:
    case mav::kPx4MainAltctl:
    case mav::kPx4MainPosctl:
    case mav::kPx4MainAcro:
    case mav::kPx4MainStabilized:
      return ApMode::kManual;
    default:
      return ApMode::kUnknown;
  }
}

double HeadingRate(double roll, double pitch, double q, double r) {
  const double c = std::cos(pitch);
  if (std::abs(c) < 1e-3) return 0;
  return (q * std::sin(roll) + r * std::cos(roll)) / c;
}

namespace {

class MavlinkLink final : public AutopilotLink {
 public:
  MavlinkLink(std::unique_ptr<ByteChannel> channel, const MavlinkLinkOptions& o,
              const protocol::LocalFrame& frame)
      : channel_(std::move(channel)),
        options_(o),
        frame_(frame),
        encoder_(o.system_id, o.component_id),
        boot_ns_(SteadyNowNs()) {}

  bool Connect(std::string* error) override {
    parser_.Reset();
    return channel_->Open(error);
  }
  void Disconnect() override { channel_->Close(); }
  bool connected() const override { return channel_->is_open(); }
  int fd() const override { return channel_->fd(); }

  bool Receive(std::vector<ApEvent>* events) override {
    uint8_t buf[2048];
    for (int i = 0; i < 64; ++i) {
      const ssize_t n = channel_->Read(buf, sizeof buf);
      if (n < 0) return false;
      if (n == 0) break;
      if (channel_->last_read_from_stranger()) {
        // A datagram from someone other than the autopilot we talk to: it redirects our
        // setpoints and commands only if it holds a valid frame from the configured autopilot.
        if (!FromAutopilot(buf, static_cast<size_t>(n))) {
          ++rejected_senders_;
          continue;
        }
        channel_->AdoptSender();
        ++peer_changes_;
        parser_.Reset();  // a partial frame of the previous peer
      }
      parser_.Feed(buf, static_cast<size_t>(n), [&](const mav::Frame& f) { OnFrame(f, events); });
    }
    return true;
  }

  bool SendHeartbeat(GatewayActivity activity, uint32_t) override {
    mav::Heartbeat hb;
    hb.type = mav::kMavTypeOnboardController;
    hb.autopilot = mav::kMavAutopilotInvalid;
    hb.base_mode = 0;
    hb.custom_mode = static_cast<uint32_t>(activity);
    hb.system_status = mav::kMavStateActive;
    return Send(hb);
  }

  bool SendSetpoint(const TurnRateSetpoint& sp) override {
    mav::SetAttitudeTarget m;
    m.time_boot_ms = BootMs();
    m.q = mav::QuaternionFromEuler(sp.bank_rad, 0.0, sp.heading_rad);
    m.thrust = options_.thrust;
    m.target_system = options_.target_system;
    m.target_component = options_.target_component;
    m.type_mask = mav::kAttIgnoreRollRate | mav::kAttIgnorePitchRate | mav::kAttIgnoreYawRate;
    return Send(m);
  }

  bool SendLoiter(const LoiterCommand& c) override {
    const protocol::Geodetic g = frame_.ToGeodetic(c.center);
    mav::CommandLong m;
    m.command = mav::kCmdDoReposition;
    m.param1 = -1;  // default ground speed
    m.param2 = mav::kRepositionChangeMode;
    m.param3 = static_cast<float>(c.radius_m);
    m.param4 = c.clockwise ? 0.0f : 1.0f;  // planes: loiter direction
    m.param5 = static_cast<float>(g.lat_deg);
    m.param6 = static_cast<float>(g.lon_deg);
    m.param7 = static_cast<float>(g.alt_m);  // AMSL (origin altitude + z)
    m.confirmation = loiter_confirmation_++;
    return SendCommand(m);
  }

  bool SendOffboard() override {
    mav::CommandLong m;
    m.command = mav::kCmdDoSetMode;
    m.param1 = mav::kModeFlagCustomModeEnabled;
    m.param2 = mav::kPx4MainOffboard;
    m.confirmation = offboard_confirmation_++;
    return SendCommand(m);
  }

  std::vector<std::pair<std::string, uint64_t>> Counters() const override {
    const auto& s = parser_.stats();
    return {{"mav_frames", s.frames},
            {"mav_crc_errors", s.crc_errors},
            {"mav_unknown_msgid", s.unknown_msgid},
            {"mav_bad_length", s.bad_length},
            {"mav_bad_flags", s.bad_flags},
            {"mav_bytes_skipped", s.bytes_skipped},
            {"mav_seq_gaps", s.seq_gaps},
            {"mav_send_failures", send_failures_},
            {"mav_foreign_frames", foreign_},
            {"mav_bad_values", bad_values_},
            {"mav_udp_rejected", rejected_senders_},
            {"mav_udp_peer_changes", peer_changes_}};
  }
  std::string Describe() const override { return "mavlink over " + channel_->Describe(); }

 private:
  uint32_t BootMs() const { return static_cast<uint32_t>((SteadyNowNs() - boot_ns_) / 1000000); }

  template <class T>
  bool Send(const T& m) {
    out_.clear();
    encoder_.Encode(m, &out_);
    if (channel_->Write(out_.data(), out_.size())) return true;
    ++send_failures_;
    return false;
  }
  bool SendCommand(mav::CommandLong m) {
    m.target_system = options_.target_system;
    m.target_component = options_.target_component;
    return Send(m);
  }

  /// Whether a datagram holds a valid frame (known message, checksum right) from the configured
  /// autopilot's system and component. Parsed on its own: nothing of it reaches parser_ unless so.
  bool FromAutopilot(const uint8_t* data, size_t n) const {
    mav::Parser probe;
    bool found = false;
    probe.Feed(data, n, [&](const mav::Frame& f) {
      found = found || (f.sysid == options_.target_system && f.compid == options_.target_component);
    });
    return found;
  }

  void OnFrame(const mav::Frame& f, std::vector<ApEvent>* events) {
    if (f.sysid != options_.target_system) {
      ++foreign_;
      return;
    }
    switch (f.msgid) {
      case mav::Heartbeat::kId: {
        if (f.compid != options_.target_component) {
          ++foreign_;
          return;
        }
        const auto hb = f.As<mav::Heartbeat>();
        events->push_back(
            ApHeartbeat{ModeFromHeartbeat(hb), (hb.base_mode & mav::kModeFlagSafetyArmed) != 0});
        break;
      }
      case mav::GlobalPositionInt::kId: {
        if (options_.local_position) return;
        const auto m = f.As<mav::GlobalPositionInt>();
        if (m.lat < -900000000 || m.lat > 900000000 || m.lon < -1800000000 || m.lon > 1800000000) {
          ++bad_values_;
          return;
        }
        // relative_alt is the height above home; home is the mission origin.
        protocol::LocalPoint p = frame_.ToLocal(
            {m.lat * 1e-7, m.lon * 1e-7, frame_.origin().alt_m + m.relative_alt * 1e-3});
        events->push_back(ApPosition{p});
        break;
      }
      case mav::LocalPositionNed::kId: {
        if (!options_.local_position) return;
        const auto m = f.As<mav::LocalPositionNed>();
        if (!std::isfinite(m.x) || !std::isfinite(m.y) || !std::isfinite(m.z)) {
          ++bad_values_;
          return;
        }
        events->push_back(ApPosition{{m.x, m.y, -static_cast<double>(m.z)}});
        break;
      }
      case mav::Attitude::kId: {
        const auto m = f.As<mav::Attitude>();
        if (!std::isfinite(m.roll) || !std::isfinite(m.pitch) || !std::isfinite(m.yaw) ||
            !std::isfinite(m.pitchspeed) || !std::isfinite(m.yawspeed)) {
          ++bad_values_;
          return;
        }
        events->push_back(ApAttitude{m.roll, m.pitch, WrapAngle(m.yaw),
                                     HeadingRate(m.roll, m.pitch, m.pitchspeed, m.yawspeed)});
        break;
      }
      case mav::VfrHud::kId: {
        const auto m = f.As<mav::VfrHud>();
        if (!std::isfinite(m.airspeed) || !std::isfinite(m.groundspeed)) {
          ++bad_values_;
          return;
        }
        events->push_back(ApSpeed{m.airspeed, m.groundspeed});
        break;
      }
      case mav::CommandAck::kId: {
        const auto m = f.As<mav::CommandAck>();
        if (m.result == mav::kResultInProgress) return;
        ApAck ack;
        if (m.command == mav::kCmdDoReposition || m.command == mav::kCmdNavLoiterUnlim) {
          ack.command = ApCommand::kLoiter;
          loiter_confirmation_ = 0;
        } else if (m.command == mav::kCmdDoSetMode) {
          ack.command = ApCommand::kOffboard;
          offboard_confirmation_ = 0;
        } else {
          return;
        }
        ack.accepted = m.result == mav::kResultAccepted;
        ack.result = m.result;
        events->push_back(ack);
        break;
      }
      default:
        break;
    }
  }

  std::unique_ptr<ByteChannel> channel_;
  MavlinkLinkOptions options_;
  protocol::LocalFrame frame_;
  mav::Encoder encoder_;
  mav::Parser parser_;
  int64_t boot_ns_;
  std::vector<uint8_t> out_;
  uint8_t loiter_confirmation_ = 0, offboard_confirmation_ = 0;
  uint64_t send_failures_ = 0, foreign_ = 0, bad_values_ = 0;
  uint64_t rejected_senders_ = 0, peer_changes_ = 0;
};

}  // namespace

std::unique_ptr<AutopilotLink> MakeMavlinkLink(std::unique_ptr<ByteChannel> channel,
                                               const MavlinkLinkOptions& options,
                                               const protocol::LocalFrame& frame) {
  return std::make_unique<MavlinkLink>(std::move(channel), options, frame);
}

}  // namespace meshsense::autopilot
