#pragma once
/// Recent poses of one aircraft (from VehicleState), and the pose at a measurement's arrival
/// time: linear interpolation between the two states around it, or dead reckoning (speed, heading,
/// turn rate) from the newest state when the measurement is newer than every state. A pose is
/// only given when the state used is within `window` of the time asked for (`extrapolate` for dead
/// reckoning past the newest state, where a late or stalled state stream is the common case).

#include <cstddef>
#include <cstdint>
#include <deque>

#include "common/util/units.h"

namespace meshsense::ingest {

struct Pose {
  double x_m = 0, y_m = 0, z_m = 0;  ///< local frame, North, East, Up [m]
  double psi_rad = 0;                ///< heading from North towards East [rad], (-pi, pi]
};

struct PoseState {
  int64_t stamp_ns = 0;
  Pose pose;
  double speed_mps = 0;      ///< ground speed used for dead reckoning [m/s]
  double turn_rate_rps = 0;  ///< [rad/s]
};

class PoseBuffer {
 public:
  explicit PoseBuffer(size_t capacity = 256) : capacity_(capacity) {}
  enum class AddResult { kAdded, kNotFinite, kRepeated };
  /// Adds a state; kNotFinite or kRepeated (a stamp already held) are ignored.
  AddResult Add(const PoseState& s);
  /// The pose at t_ns, or false when no state lies within window_ns of t_ns (or, newer than
  /// every state, when the newest is more than extrapolate_ns older; default: window_ns).
  bool Lookup(int64_t t_ns, int64_t window_ns, Pose* out, int64_t extrapolate_ns = -1) const;
  size_t size() const { return states_.size(); }
  /// Stamp of the newest state (0 if none).
  int64_t newest_ns() const { return states_.empty() ? 0 : states_.back().stamp_ns; }

 private:
  size_t capacity_;
  std::deque<PoseState> states_;  // sorted by stamp
};

}  // namespace meshsense::ingest
