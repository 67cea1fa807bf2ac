#pragma once
/// The small rules every part of meshsense shares, once (docs/architecture.md, "Each rule once"):
/// angle wrapping, seconds to nanoseconds, percentiles. Header-only and pure, so the math in
/// common/models and common/estimation may use it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace meshsense {

/// The angle in (-pi, pi] [rad].
inline double WrapAngle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0) a += 2.0 * kPi;
  return a - kPi;
}

/// Seconds to integer nanoseconds, rounded to nearest.
inline int64_t SecondsToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

/// The q-quantile (q in [0, 1]) of the values by nearest rank on (n - 1) q; 0 when empty.
inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace meshsense
