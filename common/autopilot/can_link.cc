#include <cmath>

#include "common/autopilot/autopilot_link.h"

namespace meshsense::autopilot {

namespace can = protocol::can;

namespace {

ApMode FromCan(can::Mode m) {
  switch (m) {
    case can::Mode::kOffboard:
      return ApMode::kOffboard;
    case can::Mode::kLoiter:
      return ApMode::kLoiter;
    case can::Mode::kFailsafe:
      return ApMode::kFailsafe;
    case can::Mode::kManual:
      return ApMode::kManual;
    case can::Mode::kOwn:
      return ApMode::kUnknown;
  }
  return ApMode::kUnknown;
}

class CanLink final : public AutopilotLink {
 public:
  CanLink(std::unique_ptr<FrameChannel> channel, uint8_t vehicle, const protocol::LocalFrame& frame)
      : channel_(std::move(channel)), vehicle_(vehicle), frame_(frame) {
    errors_.fill(0);
  }

  bool Connect(std::string* error) override {
    have_status_seq_ = false;
    return channel_->Open(error);
  }
  void Disconnect() override { channel_->Close(); }
  bool connected() const override { return channel_->is_open(); }
  int fd() const override { return channel_->fd(); }

  bool Receive(std::vector<ApEvent>* events) override {
    for (int i = 0; i < 512; ++i) {
      can::CanFrame f;
      const int r = channel_->Read(&f);
      if (r == 0) break;
      if (r == -1) return false;
      if (r == -2) {
        ++malformed_;
        continue;
      }
      ++frames_;
      const can::Decoded d = can::Decode(f, vehicle_);
      if (d.error != can::DecodeError::kNone) {
        ++errors_[static_cast<size_t>(d.error)];
        continue;
      }
      std::visit([&](const auto& m) { On(m, events); }, d.message);
    }
    return true;
  }

  bool SendHeartbeat(GatewayActivity activity, uint32_t plan_epoch) override {
    return Send(can::CcStatus{static_cast<uint8_t>(activity), status_seq_++,
                              static_cast<uint16_t>(plan_epoch & 0xFFFF)});
  }
  bool SendSetpoint(const TurnRateSetpoint& sp) override {
    return Send(can::CcTurnRate{command_seq_++, sp.turn_rate_rps, sp.bank_rad, sp.airspeed_mps});
  }
  bool SendLoiter(const LoiterCommand& c) override {
    const protocol::Geodetic g = frame_.ToGeodetic(c.center);
    const can::CcLoiterCenter center{g.lat_deg, g.lon_deg};
    if (!Send(center)) return false;
    can::CcLoiter l;
    l.seq = command_seq_++;
    l.counter_clockwise = !c.clockwise;
    l.radius_m = c.radius_m;
    l.rel_alt_m = c.center.z_m;
    l.center_check = can::CenterCheck(center);
    return Send(l);
  }
  bool SendOffboard() override {
    return Send(can::CcSetMode{command_seq_++, can::Mode::kOffboard});
  }

  std::vector<std::pair<std::string, uint64_t>> Counters() const override {
    std::vector<std::pair<std::string, uint64_t>> out = {{"can_frames", frames_},
                                                         {"can_malformed", malformed_},
                                                         {"can_filtered", channel_->filtered()},
                                                         {"can_status_gaps", status_gaps_},
                                                         {"can_send_failures", send_failures_}};
    for (int k = 1; k < can::kDecodeErrorKinds; ++k)
      out.emplace_back(std::string("can_") + can::ErrorName(static_cast<can::DecodeError>(k)),
                       errors_[static_cast<size_t>(k)]);
    return out;
  }
  std::string Describe() const override { return "meshsense CAN over " + channel_->Describe(); }

 private:
  template <class T>
  bool Send(const T& m) {
    if (channel_->Write(can::Encode(m, vehicle_))) return true;
    ++send_failures_;
    return false;
  }

  void On(const can::ApStatus& s, std::vector<ApEvent>* events) {
    if (have_status_seq_) status_gaps_ += static_cast<uint8_t>(s.seq - last_status_seq_ - 1);
    last_status_seq_ = s.seq;
    have_status_seq_ = true;
    events->push_back(ApHeartbeat{FromCan(s.mode), s.armed});
  }
  void On(const can::ApPosition& p, std::vector<ApEvent>* events) {
    protocol::LocalPoint l =
        frame_.ToLocal({p.lat_deg, p.lon_deg, frame_.origin().alt_m + rel_alt_m_});
    events->push_back(ApPosition{l});
  }
  void On(const can::ApAltSpeed& a, std::vector<ApEvent>* events) {
    rel_alt_m_ = a.rel_alt_m;
    events->push_back(ApSpeed{a.airspeed_mps, a.groundspeed_mps});
  }
  void On(const can::ApAttitude& a, std::vector<ApEvent>* events) {
    double yaw = a.heading_rad > M_PI ? a.heading_rad - 2 * M_PI : a.heading_rad;
    events->push_back(ApAttitude{a.roll_rad, a.pitch_rad, yaw, a.turn_rate_rps});
  }
  void On(const can::ApAck& a, std::vector<ApEvent>* events) {
    ApAck ack;
    ack.command = a.command == can::Msg::kCcLoiter ? ApCommand::kLoiter : ApCommand::kOffboard;
    ack.accepted = a.result == can::kAccepted;
    ack.result = a.result;
    events->push_back(ack);
  }
  // Frames the companion sends; seeing them here means a loop or a second companion: ignored.
  template <class T>
  void On(const T&, std::vector<ApEvent>*) {
    ++errors_[static_cast<size_t>(can::DecodeError::kUnknownId)];
  }

  std::unique_ptr<FrameChannel> channel_;
  uint8_t vehicle_;
  protocol::LocalFrame frame_;
  double rel_alt_m_ = 0;
  uint8_t status_seq_ = 0, command_seq_ = 0;
  uint8_t last_status_seq_ = 0;
  bool have_status_seq_ = false;
  uint64_t frames_ = 0, malformed_ = 0, status_gaps_ = 0, send_failures_ = 0;
  std::array<uint64_t, can::kDecodeErrorKinds> errors_{};
};

}  // namespace

std::unique_ptr<AutopilotLink> MakeCanLink(std::unique_ptr<FrameChannel> channel, uint8_t vehicle,
                                           const protocol::LocalFrame& frame) {
  return std::make_unique<CanLink>(std::move(channel), vehicle, frame);
}

}  // namespace meshsense::autopilot
