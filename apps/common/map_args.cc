#include "apps/common/map_args.h"

#include <cpl_conv.h>
#include <gdal.h>

#include <vector>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl::apps {

void MapArgs::AddTo(CLI::App* command) {
  command
      ->add_option("--map", map,
                   "Map: a geo-referenced raster (GeoTIFF, VRT, image with world file), a "
                   "tile-set CSV (Filename, Top_left_lat, Top_left_lon, Bottom_right_lat, "
                   "Bottom_right_lon), or a plain image with --map-corners")
      ->required();
  command->add_option("--map-crs", crs,
                      "CRS of a raster that has none, e.g. a world file without .prj "
                      "(EPSG:32615, WKT or PROJ)");
  command->add_option("--map-corners", corners,
                      "Corners of a plain image map: LL_LAT,LL_LON,UR_LAT,UR_LON "
                      "(lower-left and upper-right, WGS 84 degrees)");
}

long long SetToolGdalCache() {
  if (CPLGetConfigOption("GDAL_CACHEMAX", nullptr) == nullptr) {
    GDALSetCacheMax64(kToolGdalCacheBytes);
  }
  return GDALGetCacheMax64();
}

GeoMap MapArgs::Open() const {
  SetToolGdalCache();
  if (corners.empty()) return GeoMap::Open(map, GeoMapOptions{crs});
  GLVL_CHECK_ARG(crs.empty(), "--map-crs and --map-corners exclude each other: corners are WGS 84");
  std::vector<double> values;
  std::string item;
  std::stringstream text(corners);
  while (std::getline(text, item, ',')) {
    double value = 0;
    GLVL_CHECK_ARG(ParseDouble(item, &value),
                   "--map-corners '" << corners << "': '" << item << "' is not a number");
    values.push_back(value);
  }
  GLVL_CHECK_ARG(values.size() == 4, "--map-corners '" << corners << "': expected 4 numbers "
                                                       << "LL_LAT,LL_LON,UR_LAT,UR_LON, got "
                                                       << values.size());
  return GeoMap::FromCorners(map, {values[0], values[1]}, {values[2], values[3]});
}

}  // namespace glvl::apps
