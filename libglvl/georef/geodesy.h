// Geodesy on the WGS 84 ellipsoid, with GeographicLib.
#pragma once

#include <memory>
#include <opencv2/core/types.hpp>
#include <ostream>

namespace glvl {

// A WGS 84 position in degrees. Named fields, never (x, y): latitude first is the geodesists'
// order, longitude first is the GIS order, and mixing them is the classic georeferencing bug.
struct LatLon {
  double lat = 0;  // degrees north, [-90, 90]
  double lon = 0;  // degrees east, [-180, 180]
};

std::ostream& operator<<(std::ostream& out, const LatLon& position);

// Geodesic (shortest path on the ellipsoid) distance in metres.
double GeodesicDistance(const LatLon& from, const LatLon& to);

// Initial azimuth of the geodesic from `from` to `to`, degrees clockwise from north, in [0, 360).
double GeodesicAzimuth(const LatLon& from, const LatLon& to);

// The point `distance_m` metres from `from` along azimuth `azimuth_deg` (clockwise from north).
LatLon GeodesicDestination(const LatLon& from, double azimuth_deg, double distance_m);

// A local east-north-up frame tangent to the ellipsoid at `origin` (GeographicLib::LocalCartesian
// at height 0). East and north are in metres.
class LocalEnu {
 public:
  explicit LocalEnu(const LatLon& origin);
  ~LocalEnu();
  LocalEnu(const LocalEnu& other);
  LocalEnu& operator=(const LocalEnu& other);

  const LatLon& origin() const { return origin_; }
  // (east, north) in metres of a point on the ellipsoid surface.
  cv::Point2d Forward(const LatLon& position) const;
  // The point on the ellipsoid surface at (east, north) metres.
  LatLon Reverse(const cv::Point2d& east_north) const;

 private:
  struct Impl;
  LatLon origin_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
