#pragma once
/// The far end of the gateway's protocols in the simulator: turns MAVLink 2 or meshsense CAN
/// input into EmulatedAutopilot calls, and the autopilot's state into the telemetry a PX4-like
/// autopilot would send. Pure: bytes and frames in, bytes and frames out.

#include <cstdint>
#include <optional>
#include <vector>

#include "common/protocol/can_frames.h"
#include "common/protocol/geodetic.h"
#include "common/protocol/mavlink.h"
#include "services/sim/emulated_autopilot.h"

namespace meshsense::sim {

/// PX4 custom_mode, base_mode and system_status for a state (failsafe: AUTO.LOITER + CRITICAL).
protocol::mavlink::Heartbeat Px4Heartbeat(ApState state);

class MavlinkAutopilotServer {
 public:
  MavlinkAutopilotServer(EmulatedAutopilot& ap, const protocol::LocalFrame& frame, uint8_t sysid,
                         int64_t boot_ns);
  /// Bytes from the gateway; COMMAND_ACKs go to `out`.
  void Feed(const uint8_t* data, size_t n, int64_t now_ns, std::vector<uint8_t>* out);
  /// One round of telemetry (GLOBAL_POSITION_INT, LOCAL_POSITION_NED, ATTITUDE, VFR_HUD), with a
  /// HEARTBEAT first when `heartbeat`.
  void Telemetry(int64_t now_ns, bool heartbeat, std::vector<uint8_t>* out);
  /// A new peer (reconnect): drop partial input.
  void Reset() { parser_.Reset(); }
  const protocol::mavlink::ParserStats& stats() const { return parser_.stats(); }
  uint64_t commands() const { return commands_; }
  uint64_t gateway_heartbeats() const { return gateway_heartbeats_; }

 private:
  void OnFrame(const protocol::mavlink::Frame& f, int64_t now_ns, std::vector<uint8_t>* out);
  uint32_t BootMs(int64_t now_ns) const;

  EmulatedAutopilot& ap_;
  protocol::LocalFrame frame_;
  uint8_t sysid_;
  int64_t boot_ns_;
  protocol::mavlink::Encoder encoder_;
  protocol::mavlink::Parser parser_;
  uint64_t commands_ = 0, gateway_heartbeats_ = 0;
};

class CanAutopilotServer {
 public:
  CanAutopilotServer(EmulatedAutopilot& ap, const protocol::LocalFrame& frame, uint8_t vehicle,
                     int64_t boot_ns);
  void OnFrame(const protocol::can::CanFrame& f, int64_t now_ns,
               std::vector<protocol::can::CanFrame>* out);
  void Telemetry(int64_t now_ns, bool status, std::vector<protocol::can::CanFrame>* out);
  void Reset();
  uint64_t decode_errors() const { return decode_errors_; }
  uint64_t command_seq_gaps() const { return seq_gaps_; }
  uint64_t center_mismatches() const { return center_mismatches_; }
  uint64_t gateway_status() const { return gateway_status_; }

 private:
  protocol::can::Mode Mode() const;
  void Ack(uint8_t seq, protocol::can::Msg cmd, uint8_t result,
           std::vector<protocol::can::CanFrame>* out);
  void NoteSeq(uint8_t seq);

  EmulatedAutopilot& ap_;
  protocol::LocalFrame frame_;
  uint8_t vehicle_;
  int64_t boot_ns_;
  std::optional<protocol::can::CcLoiterCenter> center_;
  uint8_t status_seq_ = 0, last_command_seq_ = 0;
  bool have_seq_ = false;
  uint64_t decode_errors_ = 0, seq_gaps_ = 0, center_mismatches_ = 0, gateway_status_ = 0;
};

}  // namespace meshsense::sim
