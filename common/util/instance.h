#pragma once
// Telling a restarted service from the instance before it by its ServiceHealth samples
// (docs/operations.md "Service health"): used by the console and by meshsense-mission.

#include <algorithm>
#include <cstdint>

namespace meshsense {

/// The process instances of one service seen in its health samples: each sample's `pid`,
/// `uptime_s`, and when it arrived (`rx_s`, the receiver's monotonic clock, seconds). An
/// instance's start is estimated as rx_s - uptime_s, keeping the smallest estimate (that of the
/// least delayed sample). A sample starts a new instance when its pid differs, when its uptime
/// went back, or when its start lies more than kStartTolerance_s after the current instance's.
/// The last rule catches a restart whose first sample arrives only once its uptime has passed
/// the old instance's, as it does when rediscovery over a lossy mesh takes longer than the old
/// process had run; in a PID namespace of its own every instance is PID 1.
struct InstanceCount {
  static constexpr double kStartTolerance_s = 1.0;
  uint32_t count = 0, pid = 0;
  double uptime_s = 0, start_s = 0;

  /// Returns true when the sample is the first of a new instance (the first sample included).
  bool Update(uint32_t sample_pid, double sample_uptime_s, double rx_s) {
    const double start = rx_s - sample_uptime_s;
    const bool fresh = count == 0 || sample_pid != pid || sample_uptime_s + 0.5 < uptime_s ||
                       start > start_s + kStartTolerance_s;
    if (fresh) {
      ++count;
      start_s = start;
    } else {
      start_s = std::min(start_s, start);
    }
    pid = sample_pid;
    uptime_s = sample_uptime_s;
    return fresh;
  }
};

}  // namespace meshsense
