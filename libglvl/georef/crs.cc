#include "libglvl/georef/crs.h"

#include <ogr_spatialref.h>

#include <mutex>

#include "libglvl/util/check.h"

namespace glvl {

struct CrsTransform::Impl {
  OGRSpatialReference crs;
  OGRSpatialReference wgs84;
  std::unique_ptr<OGRCoordinateTransformation> to_wgs84;
  std::unique_ptr<OGRCoordinateTransformation> from_wgs84;
  std::mutex mutex;  // OGRCoordinateTransformation objects are not thread-safe
};

CrsTransform::CrsTransform(const std::string& definition) : impl_(std::make_shared<Impl>()) {
  GLVL_CHECK_ARG(!definition.empty(), "empty CRS definition");
  GLVL_CHECK_ARG(impl_->crs.SetFromUserInput(definition.c_str()) == OGRERR_NONE,
                 "unknown CRS '" << definition.substr(0, 200) << "'");
  impl_->wgs84.importFromEPSG(4326);
  impl_->crs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl_->wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl_->to_wgs84.reset(OGRCreateCoordinateTransformation(&impl_->crs, &impl_->wgs84));
  impl_->from_wgs84.reset(OGRCreateCoordinateTransformation(&impl_->wgs84, &impl_->crs));
  GLVL_CHECK_ARG(impl_->to_wgs84 && impl_->from_wgs84,
                 "no transformation between CRS '" << Name() << "' and WGS 84");
}

LatLon CrsTransform::ToWgs84(const cv::Point2d& xy) const {
  double x = xy.x, y = xy.y;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  GLVL_CHECK_ARG(impl_->to_wgs84->Transform(1, &x, &y), "cannot transform (" << xy.x << ", " << xy.y
                                                                             << ") from " << Name()
                                                                             << " to WGS 84");
  return {y, x};  // traditional GIS order: x = longitude, y = latitude
}

cv::Point2d CrsTransform::FromWgs84(const LatLon& position) const {
  double x = position.lon, y = position.lat;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  GLVL_CHECK_ARG(impl_->from_wgs84->Transform(1, &x, &y),
                 "cannot transform " << position << " from WGS 84 to " << Name());
  return {x, y};
}

std::string CrsTransform::Name() const {
  const char* name = impl_->crs.GetName();
  return name ? name : "unnamed CRS";
}

std::string CrsTransform::Authority() const {
  const char* authority = impl_->crs.GetAuthorityName(nullptr);
  const char* code = impl_->crs.GetAuthorityCode(nullptr);
  if (authority == nullptr || code == nullptr) return "";
  return std::string(authority) + ":" + code;
}

std::string CrsTransform::Wkt() const {
  char* wkt = nullptr;
  const char* options[] = {"FORMAT=WKT2_2018", nullptr};
  impl_->crs.exportToWkt(&wkt, options);
  std::string text = wkt ? wkt : "";
  CPLFree(wkt);
  return text;
}

bool CrsTransform::IsGeographic() const { return impl_->crs.IsGeographic() != 0; }

}  // namespace glvl
