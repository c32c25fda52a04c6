#include "libglvl/georef/geo_transform.h"

#include <gdal.h>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {
namespace {
// The half-pixel shift between OpenCV pixel centres and GDAL pixel corners.
constexpr double kCentreToCorner = 0.5;
}  // namespace

GeoTransform::GeoTransform() : forward_{0, 1, 0, 0, 0, 1}, inverse_{0, 1, 0, 0, 0, 1} {}

GeoTransform GeoTransform::FromGdal(const std::array<double, 6>& coefficients) {
  GeoTransform transform;
  transform.forward_ = coefficients;
  GLVL_CHECK_ARG(GDALInvGeoTransform(transform.forward_.data(), transform.inverse_.data()),
                 "geotransform [" << Join(coefficients) << "] is not invertible");
  return transform;
}

GeoTransform GeoTransform::NorthUp(double left, double top, double right, double bottom, int width,
                                   int height) {
  GLVL_CHECK_ARG(width > 0 && height > 0,
                 "raster size " << width << " x " << height << " must be positive");
  return FromGdal({left, (right - left) / width, 0.0, top, 0.0, (bottom - top) / height});
}

cv::Point2d GeoTransform::Apply(const cv::Point2d& pixel) const {
  cv::Point2d crs;
  GDALApplyGeoTransform(const_cast<double*>(forward_.data()), pixel.x + kCentreToCorner,
                        pixel.y + kCentreToCorner, &crs.x, &crs.y);
  return crs;
}

cv::Point2d GeoTransform::Inverse(const cv::Point2d& crs) const {
  cv::Point2d corner;
  GDALApplyGeoTransform(const_cast<double*>(inverse_.data()), crs.x, crs.y, &corner.x, &corner.y);
  return {corner.x - kCentreToCorner, corner.y - kCentreToCorner};
}

}  // namespace glvl
