// Command-line options that say which map to open, shared by the glvl tools.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "libglvl/georef/geo_map.h"

namespace glvl::apps {

struct MapArgs {
  std::string map;      // --map: a GDAL raster, a tile-set CSV, or an image with --map-corners
  std::string crs;      // --map-crs: CRS for a raster without one (world file without .prj)
  std::string corners;  // --map-corners: "LL_LAT,LL_LON,UR_LAT,UR_LON" for a plain image

  // Adds --map, --map-crs and --map-corners to `command`.
  void AddTo(CLI::App* command);
  // Opens the map they describe; throws with a message naming the option at fault. First sets
  // GDAL's block cache to kToolGdalCacheBytes unless GDAL_CACHEMAX is set (SetToolGdalCache()).
  GeoMap Open() const;
};

// The GDAL block cache of the glvl tools: 512 MiB. GDAL's own default, 5% of the memory (1.2 GB
// here), made the index build of a 4.7 km2 tile set peak at 2.16 GB; 512 MiB: 1.66 GB and 4%
// slower; 128 MiB: 1.27 GB and 14% slower. The library leaves GDAL's default alone: it is the host
// program's to set.
constexpr long long kToolGdalCacheBytes = 512ll << 20;
// Sets GDAL's block cache to kToolGdalCacheBytes unless the user set GDAL_CACHEMAX (GDAL's
// variable, as for any GDAL tool); returns the cache size in force, in bytes.
long long SetToolGdalCache();

}  // namespace glvl::apps
