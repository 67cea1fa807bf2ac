#include "common/models/rssi.h"

#include <algorithm>
#include <cmath>

namespace meshsense::models {

namespace {
constexpr double kLn10 = 2.302585092994045684;
}

double Range(const Vec4& x, const Vec3& s) {
  const double dx = x[0] - s[0], dy = x[1] - s[1], dz = s[2];
  return std::max(kMinRangeM, std::sqrt(dx * dx + dy * dy + dz * dz));
}

double RssiPredict(const Vec4& x, const Vec3& s) {
  return x[2] - 10.0 * x[3] * std::log10(Range(x, s));
}

Row4 RssiJacobian(const Vec4& x, const Vec3& s, double* h) {
  const double dx = x[0] - s[0], dy = x[1] - s[1], dz = s[2];
  const double r2 = std::max(kMinRangeM * kMinRangeM, dx * dx + dy * dy + dz * dz);
  const double log10r = 0.5 * std::log10(r2);
  const double k = -10.0 * x[3] / (r2 * kLn10);
  if (h) *h = x[2] - 10.0 * x[3] * log10r;
  return Row4(k * dx, k * dy, 1.0, -10.0 * log10r);
}

double ReceiverByteToDbm(int byte) { return 0.51 * byte - 123.1; }

int DbmToReceiverByte(double dbm) {
  const long b = std::lround((dbm + 123.1) / 0.51);
  return static_cast<int>(std::clamp<long>(b, 0, 255));
}

}  // namespace meshsense::models
