#include "services/ingest/pose_buffer.h"

#include <algorithm>
#include <cmath>

namespace meshsense::ingest {

PoseBuffer::AddResult PoseBuffer::Add(const PoseState& s) {
  const Pose& p = s.pose;
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m) ||
      !std::isfinite(p.psi_rad) || !std::isfinite(s.speed_mps) || !std::isfinite(s.turn_rate_rps))
    return AddResult::kNotFinite;
  auto it = std::upper_bound(states_.begin(), states_.end(), s.stamp_ns,
                             [](int64_t t, const PoseState& e) { return t < e.stamp_ns; });
  if (it != states_.begin() && std::prev(it)->stamp_ns == s.stamp_ns) return AddResult::kRepeated;
  states_.insert(it, s);
  while (states_.size() > capacity_) states_.pop_front();
  return AddResult::kAdded;
}

bool PoseBuffer::Lookup(int64_t t, int64_t window, Pose* out, int64_t extrapolate) const {
  if (states_.empty()) return false;
  auto hi = std::upper_bound(states_.begin(), states_.end(), t,
                             [](int64_t v, const PoseState& e) { return v < e.stamp_ns; });
  if (hi == states_.end()) {
    // Newer than every state: dead reckoning from the newest (constant speed and turn rate).
    const PoseState& s = states_.back();
    const double dt = static_cast<double>(t - s.stamp_ns) * 1e-9;
    if (t - s.stamp_ns > (extrapolate >= 0 ? extrapolate : window)) return false;
    const double u = s.turn_rate_rps, half = 0.5 * u * dt;
    const double sinc = std::abs(half) < 1e-9 ? 1.0 : std::sin(half) / half;
    out->x_m = s.pose.x_m + s.speed_mps * sinc * std::cos(s.pose.psi_rad + half) * dt;
    out->y_m = s.pose.y_m + s.speed_mps * sinc * std::sin(s.pose.psi_rad + half) * dt;
    out->z_m = s.pose.z_m;
    out->psi_rad = WrapAngle(s.pose.psi_rad + u * dt);
    return true;
  }
  if (hi == states_.begin()) {
    // Older than every state: the oldest, if close enough.
    if (hi->stamp_ns - t > window) return false;
    *out = hi->pose;
    return true;
  }
  const PoseState& a = *std::prev(hi);
  const PoseState& b = *hi;
  if (t - a.stamp_ns > window && b.stamp_ns - t > window) return false;
  const double f =
      static_cast<double>(t - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  out->x_m = a.pose.x_m + f * (b.pose.x_m - a.pose.x_m);
  out->y_m = a.pose.y_m + f * (b.pose.y_m - a.pose.y_m);
  out->z_m = a.pose.z_m + f * (b.pose.z_m - a.pose.z_m);
  out->psi_rad = WrapAngle(a.pose.psi_rad + f * WrapAngle(b.pose.psi_rad - a.pose.psi_rad));
  return true;
}

}  // namespace meshsense::ingest
