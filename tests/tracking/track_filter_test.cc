#include "libglvl/tracking/track_filter.h"

#include <cmath>
#include <stdexcept>

#include "libglvl/localization/integrity.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("TrackFilter: motion, update and gate are the Kalman filter's known answers",
          "[tracking]") {
  const LatLon start{60.45, 22.27};
  TrackFilter filter;
  CHECK_FALSE(filter.initialized());
  GLVL_CHECK_THROWS(filter.Move({1, 0}, 1), std::invalid_argument, "Move before Reset");
  filter.Reset(start, 2.0);
  CHECK(filter.initialized());
  CHECK(GeodesicDistance(filter.position(), start) < 1e-6);
  CHECK(filter.sigma_m() == Approx(2.0));
  CHECK(AxisSigma(RadialSigma(0.7)) == Approx(0.7));
  CHECK(RadialSigma(1.0) == Approx(RadialGaussianQuantile(kOneSigmaProbability)));

  // 30 m east and 40 m north: 50 m on azimuth 36.87 degrees; sigmas add in quadrature.
  filter.Move({30, 40}, 1.5);
  CHECK(GeodesicDistance(start, filter.position()) == Approx(50).margin(1e-3));
  CHECK(GeodesicAzimuth(start, filter.position()) == Approx(36.8699).margin(1e-3));
  CHECK(filter.sigma_m() == Approx(2.5));  // sqrt(2^2 + 1.5^2)

  // A fix 10 m east of the estimate with the same sigma: the update goes halfway and the sigma
  // shrinks by sqrt(2); the squared Mahalanobis distance is d^2 / (2 axis^2).
  const LatLon here = filter.position();
  const LatLon east = GeodesicDestination(here, 90, 10);
  const double axis = AxisSigma(2.5);
  CHECK(filter.Mahalanobis2(east, 2.5) == Approx(100 / (2 * axis * axis)).epsilon(1e-6));
  filter.Update(east, 2.5);
  CHECK(GeodesicDistance(here, filter.position()) == Approx(5).margin(1e-3));
  CHECK(filter.sigma_m() == Approx(2.5 / std::sqrt(2.0)));
  GLVL_CHECK_THROWS(filter.Reset(start, 0), std::invalid_argument, "sigma_m = 0, must be > 0");
}

}  // namespace
}  // namespace glvl
