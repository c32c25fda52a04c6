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
  // Opens the map they describe; throws with a message naming the option at fault.
  GeoMap Open() const;
};

}  // namespace glvl::apps
