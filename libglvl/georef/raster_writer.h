// Writing geo-referenced rasters (a degraded map from the simulator, a synthetic test map).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "libglvl/georef/geo_transform.h"

namespace glvl {

// Writes `image` (CV_8UC1 gray or CV_8UC3 BGR) as a GeoTIFF at `path` with the given transform
// and CRS (anything OGR reads: "EPSG:4326", WKT). A non-empty `mask` (CV_8UC1, 0 = no data)
// becomes an alpha band. Throws std::invalid_argument for a bad image or CRS and
// std::runtime_error when the file cannot be written.
void WriteGeoTiff(const std::string& path, const cv::Mat& image, const GeoTransform& transform,
                  const std::string& crs, const cv::Mat& mask = {});

}  // namespace glvl
