// The map the localizer gets, made worse independently of the frames: coarser ground resolution,
// blur, colour grade; written as a GeoTIFF in the source map's CRS.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/geo_transform.h"
#include "libglvl/simulation/simulation_options.h"

namespace glvl {

struct DegradedMap {
  cv::Mat image;           // BGR or gray, 8-bit, as the source map's channels
  cv::Mat mask;            // CV_8UC1, 0 where the source has no data (holes stay holes)
  GeoTransform transform;  // spans the same ground as the source raster, edge to edge
  std::string crs;         // the source map's CRS, as WKT
};

// Degrades the whole of `map`: resamples it to options.resolution_m (GDAL area averaging; the
// pixel count is rounded, so the resolution is met to well under 1% on maps of more than a
// hundred pixels) and applies the blur and colour grade. The result is held in memory at its
// own resolution; throws std::invalid_argument when it would exceed 40 megapixels (choose a
// coarser resolution_m) or when resolution_m is finer than the source's.
DegradedMap DegradeMap(const GeoMap& map, const MapDegradationOptions& options);

// DegradeMap() written to `path` with WriteGeoTiff(), holes as an alpha band, so that
// GeoMap::Open(path) reads it back geo-referenced.
void WriteDegradedMap(const GeoMap& map, const MapDegradationOptions& options,
                      const std::string& path);

}  // namespace glvl
