#include "common/mesh/delivery.h"

#include <algorithm>

namespace meshsense::mesh {

void DeliveryTracker::Receive(uint32_t seq, int64_t now_ns, const Eigen::Vector3d& sender_pos,
                              const Eigen::Vector3d& receiver_pos, const TrialSink& trial) {
  if (have_last_ && seq <= last_seq_) {
    if (seq == last_seq_) return;  // duplicate
    window_.clear();               // sender restarted
    have_last_ = false;
  }
  if (have_last_) {
    const uint32_t gap = seq - last_seq_ - 1;
    // Cap the interpolation of a long outage: beyond 3600 missing heartbeats, count without trials.
    const uint32_t interpolate = std::min<uint32_t>(gap, 3600);
    for (uint32_t k = 1; k <= interpolate; ++k) {
      const double a = static_cast<double>(k) / static_cast<double>(gap + 1);
      const Eigen::Vector3d p = last_pos_ + a * (sender_pos - last_pos_);
      if (trial) trial((p - receiver_pos).norm(), false);
    }
    lost_total_ += gap;
  }
  last_distance_m_ = (sender_pos - receiver_pos).norm();
  if (trial) trial(last_distance_m_, true);
  ++received_total_;
  last_seq_ = seq;
  last_pos_ = sender_pos;
  have_last_ = true;
  window_.push_back({seq, now_ns});
  Trim(now_ns);
}

void DeliveryTracker::Trim(int64_t now_ns) const {
  while (!window_.empty() && window_.front().at_ns < now_ns - window_ns_) window_.pop_front();
}

uint64_t DeliveryTracker::Expected(int64_t now_ns, int64_t period_ns) const {
  Trim(now_ns);
  if (!have_last_) return 0;
  if (window_.empty()) return static_cast<uint64_t>(window_ns_ / std::max<int64_t>(1, period_ns));
  // From the first heartbeat in the window to the last, plus those that should have come since.
  const uint64_t span = window_.back().seq - window_.front().seq + 1;
  const int64_t since = now_ns - window_.back().at_ns;
  const uint64_t overdue = since > period_ns * 3 / 2 ? static_cast<uint64_t>(since / period_ns) : 0;
  return span + overdue;
}

double DeliveryTracker::Ratio(int64_t now_ns, int64_t period_ns) const {
  const uint64_t expected = Expected(now_ns, period_ns);
  if (expected == 0) return have_last_ ? 0.0 : 1.0;
  return std::min(1.0, static_cast<double>(window_.size()) / static_cast<double>(expected));
}

}  // namespace meshsense::mesh
