// Tiling: an overlapping grid of square patches over a GeoMap, the unit of retrieval.
#pragma once

#include <array>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "libglvl/georef/geo_map.h"
#include "libglvl/util/config.h"

namespace glvl {

struct TilingOptions {
  // Side of a square patch, in `unit`s. 150 m is about the footprint of a frame from 100-150 m.
  double size = 150;
  // Distance between neighbouring patch origins, in `unit`s; at most `size`, so that patches
  // cover the map (size / 2 gives the 50% overlap retrieval usually wants).
  double stride = 75;
  // "m": metres on the ground (converted with the map's metres per pixel); "px": map pixels.
  std::string unit = "m";

  bool IsValid(std::string* error) const;
  static TilingOptions FromConfig(Config& block);
};

struct Patch {
  int id = 0;                     // index in the tiling, row-major
  int row = 0, col = 0;           // grid position
  cv::Rect window;                // map pixels covered
  LatLon centre;                  // WGS 84 of the window centre
  std::array<LatLon, 4> corners;  // WGS 84 of the window's outer corners: TL, TR, BR, BL

  // True when map pixel `pixel` (glvl convention) lies in the window.
  bool Contains(const cv::Point2d& pixel) const;
};

// Cuts `map` into patches. The grid starts at the top-left pixel; the last row and column are
// shifted to end on the map's edge, so every pixel is covered and no patch reaches outside. A map
// smaller than one patch gives one patch covering the whole map.
std::vector<Patch> TileMap(const GeoMap& map, const TilingOptions& options);

}  // namespace glvl
