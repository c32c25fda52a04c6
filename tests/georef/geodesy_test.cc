#include "libglvl/georef/geodesy.h"

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("Geodesy: known geodesic distances on WGS 84", "[georef]") {
  // GeographicLib's documented example: JFK to LHR is 5551.76 km.
  CHECK(GeodesicDistance({40.6, -73.8}, {51.6, -0.5}) == Approx(5551759.4).margin(0.1));
  // One degree of latitude at the equator: 110574.389 m (WGS 84 meridian arc).
  CHECK(GeodesicDistance({0, 0}, {1, 0}) == Approx(110574.389).margin(1e-3));
  // One degree of longitude on the equator: a * pi / 180 = 111319.491 m.
  CHECK(GeodesicDistance({0, 0}, {0, 1}) == Approx(111319.4908).margin(1e-3));
  CHECK(GeodesicDistance({46.8, -92.0}, {46.8, -92.0}) == 0.0);
}

TEST_CASE("Geodesy: azimuth and destination are inverse", "[georef]") {
  const LatLon start{60.4, 22.46};
  CHECK(GeodesicAzimuth(start, {61.0, 22.46}) == Approx(0.0).margin(1e-9));
  CHECK(GeodesicAzimuth(start, {60.4, 22.47}) == Approx(90.0).margin(0.01));
  const LatLon end = GeodesicDestination(start, 123.0, 850.0);
  CHECK(GeodesicDistance(start, end) == Approx(850.0).margin(1e-6));
  CHECK(GeodesicAzimuth(start, end) == Approx(123.0).margin(1e-6));
}

TEST_CASE("Geodesy: local east-north frame round trip", "[georef]") {
  const LocalEnu enu({46.8426, -91.9945});
  const LatLon p = GeodesicDestination(enu.origin(), 90.0, 100.0);
  const cv::Point2d en = enu.Forward(p);
  CHECK(en.x == Approx(100.0).margin(1e-3));
  CHECK(en.y == Approx(0.0).margin(1e-3));
  const LatLon back = enu.Reverse(en);
  CHECK(back.lat == Approx(p.lat).margin(1e-11));
  CHECK(back.lon == Approx(p.lon).margin(1e-11));
  const LocalEnu copy = enu;
  CHECK(copy.Forward(p).x == en.x);
}

}  // namespace
}  // namespace glvl
