// Tiling: an overlapping grid of square patches over a GeoMap, the unit of retrieval.
#pragma once

#include <array>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "libglvl/georef/geo_map.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

// The unit of a tiling's size and stride: kMeters ("m", metres on the ground, converted with the
// map's metres per pixel) or kPixels ("px", map pixels).
enum class TileUnit { kMeters, kPixels };
inline constexpr EnumName<TileUnit> kTileUnitNames[] = {{TileUnit::kMeters, "m"},
                                                        {TileUnit::kPixels, "px"}};

struct TilingOptions {
  // Side of a square patch, in `unit`s. 150 m is about the footprint of a frame from 100-150 m.
  double size = 150;
  // Distance between neighbouring patch origins, in `unit`s; at most `size`, so that patches
  // cover the map (size / 2 gives the 50% overlap retrieval usually wants).
  double stride = 75;
  TileUnit unit = TileUnit::kMeters;

  bool IsValid(std::string* error) const;
  // ReadOptions() and WriteOptions() (libglvl/util/options.h) of Bind() below.
  static TilingOptions FromConfig(Config& block);
  Config ToConfig() const;
  // The unit as config files write it: "m" or "px".
  std::string UnitName() const { return NameOf(unit, kTileUnitNames); }
};
void Bind(Config& block, TilingOptions* o);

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
