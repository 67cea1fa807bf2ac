#pragma once
/// WGS-84 geodetic coordinates <-> the mission's local frame (x North, y East, z Up [m]) about a
/// configured origin. x and y are the East-North-Up tangent-plane coordinates of the point's
/// projection to the origin's ellipsoidal height; z is the height above the origin (flat ground,
/// so z is AGL as docs/models.md defines it). The two conversions invert each other to well below a
/// millimetre within tens of kilometres of the origin. The geodesy is GeographicLib's (Debian's
/// libgeographiclib: `Geocentric`, `LocalCartesian`); this file only fixes the frame's axes.

#include <array>

#include <GeographicLib/LocalCartesian.hpp>

namespace meshsense::protocol {

struct Geodetic {
  double lat_deg = 0;
  double lon_deg = 0;
  double alt_m = 0;  ///< ellipsoidal (autopilots report MSL; the difference is a constant offset)
};

struct LocalPoint {
  double x_m = 0;  ///< North
  double y_m = 0;  ///< East
  double z_m = 0;  ///< Up, above the origin
};

/// Default mission origin: the Table Mountain test site near Boulder, Colorado (thesis ch. 4,
/// approximate).
inline constexpr Geodetic kDefaultOrigin{40.1300, -105.2400, 1700.0};

namespace wgs84 {
inline constexpr double kA = 6378137.0;            ///< semi-major axis [m]
inline constexpr double kF = 1.0 / 298.257223563;  ///< flattening
inline constexpr double kE2 = kF * (2.0 - kF);     ///< first eccentricity squared
}  // namespace wgs84

/// Earth-centred, Earth-fixed [m] of a geodetic point, and back (GeographicLib::Geocentric).
std::array<double, 3> GeodeticToEcef(const Geodetic& g);
Geodetic EcefToGeodetic(const std::array<double, 3>& ecef);

class LocalFrame {
 public:
  explicit LocalFrame(const Geodetic& origin = kDefaultOrigin);
  LocalPoint ToLocal(const Geodetic& g) const;
  Geodetic ToGeodetic(const LocalPoint& p) const;
  const Geodetic& origin() const { return origin_; }

 private:
  Geodetic origin_;
  GeographicLib::LocalCartesian enu_;  // East-North-Up about the origin
};

}  // namespace meshsense::protocol
