#include "libglvl/georef/geodesy.h"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <iomanip>

namespace glvl {

std::ostream& operator<<(std::ostream& out, const LatLon& position) {
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << std::fixed << std::setprecision(7) << position.lat << ", " << position.lon;
  out.flags(flags);
  out.precision(precision);
  return out;
}

double GeodesicDistance(const LatLon& from, const LatLon& to) {
  double distance = 0;
  GeographicLib::Geodesic::WGS84().Inverse(from.lat, from.lon, to.lat, to.lon, distance);
  return distance;
}

double GeodesicAzimuth(const LatLon& from, const LatLon& to) {
  double distance = 0, azimuth_from = 0, azimuth_to = 0;
  GeographicLib::Geodesic::WGS84().Inverse(from.lat, from.lon, to.lat, to.lon, distance,
                                           azimuth_from, azimuth_to);
  return azimuth_from < 0 ? azimuth_from + 360.0 : azimuth_from;
}

LatLon GeodesicDestination(const LatLon& from, double azimuth_deg, double distance_m) {
  LatLon to;
  GeographicLib::Geodesic::WGS84().Direct(from.lat, from.lon, azimuth_deg, distance_m, to.lat,
                                          to.lon);
  return to;
}

struct LocalEnu::Impl {
  GeographicLib::LocalCartesian cartesian;
};

LocalEnu::LocalEnu(const LatLon& origin)
    : origin_(origin),
      impl_(std::make_unique<Impl>(
          Impl{GeographicLib::LocalCartesian(origin.lat, origin.lon, 0.0)})) {}
LocalEnu::~LocalEnu() = default;
LocalEnu::LocalEnu(const LocalEnu& other)
    : origin_(other.origin_), impl_(std::make_unique<Impl>(*other.impl_)) {}
LocalEnu& LocalEnu::operator=(const LocalEnu& other) {
  origin_ = other.origin_;
  impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}

cv::Point2d LocalEnu::Forward(const LatLon& position) const {
  double east = 0, north = 0, up = 0;
  impl_->cartesian.Forward(position.lat, position.lon, 0.0, east, north, up);
  return {east, north};
}

LatLon LocalEnu::Reverse(const cv::Point2d& east_north) const {
  // A point on the ellipsoid has a small negative "up" in the tangent frame; solve for it so
  // that Reverse(Forward(p)) == p: two fixed-point steps converge to well below a micrometre
  // for distances up to tens of kilometres.
  double up = 0;
  LatLon position;
  for (int i = 0; i < 3; ++i) {
    double height = 0;
    impl_->cartesian.Reverse(east_north.x, east_north.y, up, position.lat, position.lon, height);
    up -= height;
  }
  return position;
}

}  // namespace glvl
