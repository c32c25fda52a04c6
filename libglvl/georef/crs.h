// CrsTransform: a coordinate reference system and its transforms to and from WGS 84 (GDAL/OGR).
#pragma once

#include <memory>
#include <opencv2/core/types.hpp>
#include <string>

#include "libglvl/georef/geodesy.h"

namespace glvl {

class CrsTransform {
 public:
  // `definition` is anything OGRSpatialReference::SetFromUserInput() accepts: "EPSG:32615",
  // WKT, a PROJ string. Throws std::invalid_argument naming the definition when OGR rejects it.
  explicit CrsTransform(const std::string& definition);

  // WGS 84 of CRS coordinates, given in the CRS's (x, y) = (easting, northing) or
  // (longitude, latitude) order whatever the CRS's official axis order is
  // (OAMS_TRADITIONAL_GIS_ORDER), which is also GDAL's geotransform order.
  LatLon ToWgs84(const cv::Point2d& xy) const;
  cv::Point2d FromWgs84(const LatLon& position) const;

  // "WGS 84 / UTM zone 15N".
  std::string Name() const;
  // "EPSG:32615", or "" when OGR finds no authority code.
  std::string Authority() const;
  std::string Wkt() const;
  bool IsGeographic() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;  // immutable but for the mutex; shared by copies
};

}  // namespace glvl
