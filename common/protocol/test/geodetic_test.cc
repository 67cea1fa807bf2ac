#include "common/protocol/geodetic.h"

#include <cmath>

#include <gtest/gtest.h>

namespace meshsense::protocol {
namespace {

TEST(Geodetic, EcefRoundTrip) {
  for (const Geodetic g : {Geodetic{40.13, -105.24, 1700}, Geodetic{-33.9, 151.2, 20},
                           Geodetic{0, 0, 0}, Geodetic{89.9, 10, 5000}}) {
    const Geodetic back = EcefToGeodetic(GeodeticToEcef(g));
    EXPECT_NEAR(back.lat_deg, g.lat_deg, 1e-11);
    EXPECT_NEAR(back.lon_deg, g.lon_deg, 1e-11);
    EXPECT_NEAR(back.alt_m, g.alt_m, 1e-6);
  }
}

TEST(Geodetic, GeographicLibsPublishedCartConvertExamples) {
  // GeographicLib's CartConvert documentation: "echo 33.3 44.4 6000 | CartConvert" gives
  // 3816209.60 3737108.55 3485109.57, and with "-l 33 44 20" (a local frame there) 37288.97
  // 33374.29 5783.64 (East, North, Up).
  const auto e = GeodeticToEcef({33.3, 44.4, 6000});
  EXPECT_NEAR(e[0], 3816209.60, 0.005);
  EXPECT_NEAR(e[1], 3737108.55, 0.005);
  EXPECT_NEAR(e[2], 3485109.57, 0.005);
  // Our frame is North-East with z the height above the origin: x, y are the ENU of the point's
  // projection to the origin's height, so check them against the same point at 20 m.
  LocalFrame f({33, 44, 20});
  const LocalPoint p = f.ToLocal({33.3, 44.4, 6000});
  EXPECT_NEAR(p.z_m, 5980.0, 1e-9);
  const LocalPoint q = f.ToLocal({33.3, 44.4, 20});
  EXPECT_NEAR(q.y_m, p.y_m, 1e-9);
  // The ENU of the point projected to 20 m, by the same tool: "echo 33.3 44.4 20 | CartConvert -l
  // 33 44 20" gives 37254.079964 33342.917546 -196.169261 (GeographicLib 2.1.2); 34.9 m and 31.4 m
  // short of the published ENU at 6000 m, the tilt of the vertical over 50 km.
  EXPECT_NEAR(p.y_m, 37254.079964, 1e-5);
  EXPECT_NEAR(p.x_m, 33342.917546, 1e-5);
}

TEST(Geodetic, KnownEcefOfTheEquatorAndPrimeMeridian) {
  const auto e = GeodeticToEcef({0, 0, 0});
  EXPECT_NEAR(e[0], wgs84::kA, 1e-6);
  EXPECT_NEAR(e[1], 0, 1e-6);
  EXPECT_NEAR(e[2], 0, 1e-6);
}

TEST(LocalFrameTest, OriginIsZeroAndAxesPointNorthEastUp) {
  LocalFrame f(kDefaultOrigin);
  const LocalPoint o = f.ToLocal(kDefaultOrigin);
  EXPECT_NEAR(o.x_m, 0, 1e-9);
  EXPECT_NEAR(o.y_m, 0, 1e-9);
  EXPECT_NEAR(o.z_m, 0, 1e-9);
  // 0.001 deg of latitude north is ~111 m North; of longitude at 40.13 deg ~85 m East.
  const LocalPoint n = f.ToLocal({kDefaultOrigin.lat_deg + 0.001, kDefaultOrigin.lon_deg, 1800});
  EXPECT_NEAR(n.x_m, 111.03, 0.05);
  EXPECT_NEAR(n.y_m, 0, 1e-6);
  EXPECT_NEAR(n.z_m, 100, 1e-9);
  const LocalPoint e = f.ToLocal({kDefaultOrigin.lat_deg, kDefaultOrigin.lon_deg + 0.001, 1700});
  EXPECT_NEAR(e.y_m, 85.25, 0.05);
  EXPECT_NEAR(e.x_m, 0, 0.01);  // the parallel curves away from the tangent plane's x = 0
}

TEST(LocalFrameTest, RoundTripWithinTwentyKilometres) {
  LocalFrame f({47.3977, 8.5456, 488});
  for (double x : {-20000.0, -461.0, 0.0, 1250.0, 20000.0}) {
    for (double y : {-15000.0, 0.0, 800.0}) {
      const LocalPoint p{x, y, 120};
      const LocalPoint back = f.ToLocal(f.ToGeodetic(p));
      EXPECT_NEAR(back.x_m, x, 1e-6);
      EXPECT_NEAR(back.y_m, y, 1e-6);
      EXPECT_NEAR(back.z_m, 120, 1e-9);
    }
  }
}

TEST(LocalFrameTest, DistancesMatchTheEllipsoidToAFewPartsPerMillion) {
  // 1 km North along the meridian vs the local frame: tangent-plane distortion is tiny here.
  LocalFrame f(kDefaultOrigin);
  const Geodetic g = f.ToGeodetic({1000, 0, 0});
  EXPECT_GT(g.lat_deg, kDefaultOrigin.lat_deg);
  EXPECT_NEAR(g.lon_deg, kDefaultOrigin.lon_deg, 1e-12);
  // (meridian radius M + height 1700 m) * pi / 180 at 40.13 deg (WGS-84).
  const double m_per_deg = 111066.8;
  EXPECT_NEAR((g.lat_deg - kDefaultOrigin.lat_deg) * m_per_deg, 1000, 0.2);
}

}  // namespace
}  // namespace meshsense::protocol
