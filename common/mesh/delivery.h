#pragma once
/// Per-link delivery measured from heartbeat sequence gaps: a sliding window of received sequence
/// numbers, and (distance, delivered) trials for the link-model fit, with the sender's position at
/// a lost heartbeat interpolated between the heartbeats around the gap.

#include <cstdint>
#include <deque>
#include <functional>

#include <Eigen/Core>

namespace meshsense::mesh {

class DeliveryTracker {
 public:
  /// `trial(distance_m, delivered)` is called once per heartbeat the sender sent (received or
  /// lost).
  using TrialSink = std::function<void(double distance_m, bool delivered)>;

  explicit DeliveryTracker(double window_s = 10.0)
      : window_ns_(static_cast<int64_t>(window_s * 1e9)) {}

  /// A heartbeat `seq` from a sender at `sender_pos`, received at local time `now_ns` while the
  /// receiver was at `receiver_pos`. A seq lower than the last one means the sender restarted.
  void Receive(uint32_t seq, int64_t now_ns, const Eigen::Vector3d& sender_pos,
               const Eigen::Vector3d& receiver_pos, const TrialSink& trial = {});

  /// Delivery ratio over the window ending at now_ns: received / expected (1 when nothing expected
  /// yet; 0 once the sender has been silent for a whole window). `period_ns` is the nominal
  /// heartbeat period, used to count heartbeats missing since the last one received.
  double Ratio(int64_t now_ns, int64_t period_ns) const;
  /// Heartbeats expected in the window.
  uint64_t Expected(int64_t now_ns, int64_t period_ns) const;
  uint64_t received_total() const { return received_total_; }
  uint64_t lost_total() const { return lost_total_; }
  double last_distance_m() const { return last_distance_m_; }

 private:
  struct Rx {
    uint32_t seq;
    int64_t at_ns;
  };
  void Trim(int64_t now_ns) const;
  int64_t window_ns_;
  mutable std::deque<Rx> window_;
  bool have_last_ = false;
  uint32_t last_seq_ = 0;
  Eigen::Vector3d last_pos_ = Eigen::Vector3d::Zero();
  uint64_t received_total_ = 0, lost_total_ = 0;
  double last_distance_m_ = -1;
};

}  // namespace meshsense::mesh
