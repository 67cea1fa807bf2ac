#include "common/protocol/geodetic.h"

#include <cmath>

namespace meshsense::protocol {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}  // namespace

std::array<double, 3> GeodeticToEcef(const Geodetic& g) {
  const double lat = g.lat_deg * kDeg, lon = g.lon_deg * kDeg;
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = wgs84::kA / std::sqrt(1.0 - wgs84::kE2 * s * s);
  return {(n + g.alt_m) * c * std::cos(lon), (n + g.alt_m) * c * std::sin(lon),
          (n * (1.0 - wgs84::kE2) + g.alt_m) * s};
}

Geodetic EcefToGeodetic(const std::array<double, 3>& e) {
  const double p = std::hypot(e[0], e[1]);
  const double lon = std::atan2(e[1], e[0]);
  double lat = std::atan2(e[2], p * (1.0 - wgs84::kE2));
  double h = 0;
  for (int i = 0; i < 8; ++i) {
    const double s = std::sin(lat);
    const double n = wgs84::kA / std::sqrt(1.0 - wgs84::kE2 * s * s);
    // Height from whichever of cos/sin is better conditioned.
    h = std::abs(std::cos(lat)) > 1e-3 ? p / std::cos(lat) - n : e[2] / s - n * (1.0 - wgs84::kE2);
    const double next = std::atan2(e[2], p * (1.0 - wgs84::kE2 * n / (n + h)));
    if (std::abs(next - lat) < 1e-15) {
      lat = next;
      break;
    }
    lat = next;
  }
  return {lat / kDeg, lon / kDeg, h};
}

LocalFrame::LocalFrame(const Geodetic& origin)
    : origin_(origin),
      origin_ecef_(GeodeticToEcef(origin)),
      sin_lat_(std::sin(origin.lat_deg * kDeg)),
      cos_lat_(std::cos(origin.lat_deg * kDeg)),
      sin_lon_(std::sin(origin.lon_deg * kDeg)),
      cos_lon_(std::cos(origin.lon_deg * kDeg)) {}

std::array<double, 3> LocalFrame::Enu(const std::array<double, 3>& ecef) const {
  const double dx = ecef[0] - origin_ecef_[0], dy = ecef[1] - origin_ecef_[1],
               dz = ecef[2] - origin_ecef_[2];
  const double east = -sin_lon_ * dx + cos_lon_ * dy;
  const double north = -sin_lat_ * cos_lon_ * dx - sin_lat_ * sin_lon_ * dy + cos_lat_ * dz;
  const double up = cos_lat_ * cos_lon_ * dx + cos_lat_ * sin_lon_ * dy + sin_lat_ * dz;
  return {east, north, up};
}

LocalPoint LocalFrame::ToLocal(const Geodetic& g) const {
  const auto enu = Enu(GeodeticToEcef({g.lat_deg, g.lon_deg, origin_.alt_m}));
  return {enu[1], enu[0], g.alt_m - origin_.alt_m};
}

Geodetic LocalFrame::ToGeodetic(const LocalPoint& p) const {
  // Find the point with ENU (east = y, north = x, up = u) that lies at the origin's height:
  // Newton on u (dh/du is 1 to within the tangent plane's tilt).
  double u = 0;
  Geodetic g;
  for (int i = 0; i < 6; ++i) {
    const double e = p.y_m, n = p.x_m;
    const std::array<double, 3> ecef = {
        origin_ecef_[0] - sin_lon_ * e - sin_lat_ * cos_lon_ * n + cos_lat_ * cos_lon_ * u,
        origin_ecef_[1] + cos_lon_ * e - sin_lat_ * sin_lon_ * n + cos_lat_ * sin_lon_ * u,
        origin_ecef_[2] + cos_lat_ * n + sin_lat_ * u};
    g = EcefToGeodetic(ecef);
    const double err = g.alt_m - origin_.alt_m;
    if (std::abs(err) < 1e-9) break;
    u -= err;
  }
  return {g.lat_deg, g.lon_deg, origin_.alt_m + p.z_m};
}

}  // namespace meshsense::protocol
