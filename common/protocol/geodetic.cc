#include "common/protocol/geodetic.h"

#include <cmath>

#include <GeographicLib/Geocentric.hpp>

namespace meshsense::protocol {

std::array<double, 3> GeodeticToEcef(const Geodetic& g) {
  std::array<double, 3> e{};
  GeographicLib::Geocentric::WGS84().Forward(g.lat_deg, g.lon_deg, g.alt_m, e[0], e[1], e[2]);
  return e;
}

Geodetic EcefToGeodetic(const std::array<double, 3>& e) {
  Geodetic g;
  GeographicLib::Geocentric::WGS84().Reverse(e[0], e[1], e[2], g.lat_deg, g.lon_deg, g.alt_m);
  return g;
}

LocalFrame::LocalFrame(const Geodetic& origin)
    : origin_(origin),
      enu_(origin.lat_deg, origin.lon_deg, origin.alt_m, GeographicLib::Geocentric::WGS84()) {}

LocalPoint LocalFrame::ToLocal(const Geodetic& g) const {
  // x, y: the tangent-plane coordinates of the point's projection to the origin's height.
  double east = 0, north = 0, up = 0;
  enu_.Forward(g.lat_deg, g.lon_deg, origin_.alt_m, east, north, up);
  return {north, east, g.alt_m - origin_.alt_m};
}

Geodetic LocalFrame::ToGeodetic(const LocalPoint& p) const {
  // The point with ENU (east = y, north = x, up = u) that lies at the origin's height: Newton on
  // u (dh/du is 1 to within the tangent plane's tilt).
  double u = 0;
  Geodetic g;
  for (int i = 0; i < 6; ++i) {
    enu_.Reverse(p.y_m, p.x_m, u, g.lat_deg, g.lon_deg, g.alt_m);
    const double err = g.alt_m - origin_.alt_m;
    if (std::abs(err) < 1e-9) break;
    u -= err;
  }
  return {g.lat_deg, g.lon_deg, origin_.alt_m + p.z_m};
}

}  // namespace meshsense::protocol
