// glvl-localize info: what a map is, as glvl reads it.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/common/map_args.h"
#include "apps/localize/commands.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/util/strings.h"

namespace glvl::apps {

std::function<int()> AddInfoCommand(CLI::App* app) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* info = app->add_subcommand(
      "info", "Print a map's size, CRS, ground resolution, WGS 84 extent and tiles");
  args->AddTo(info);
  info->footer(
      "Examples:\n"
      "  glvl-localize info --map data/brighton/map/odm_orthophoto.tif\n"
      "  glvl-localize info --map ../shared/data/turku/tiles/map.csv\n"
      "  glvl-localize info --map satellite.png --map-corners 60.40,22.46,60.41,22.47\n");
  return [args]() {
    const GeoMap map = args->Open();
    const cv::Point2d resolution = map.ground_resolution();
    const GeoBounds extent = map.extent();
    const double width_m =
        GeodesicDistance({(extent.min_lat + extent.max_lat) / 2, extent.min_lon},
                         {(extent.min_lat + extent.max_lat) / 2, extent.max_lon});
    const double height_m =
        GeodesicDistance({extent.min_lat, extent.min_lon}, {extent.max_lat, extent.min_lon});
    const std::string authority = map.crs().Authority();
    std::printf("map         %s\n", map.path().c_str());
    std::printf("size        %d x %d px, %d channel%s\n", map.width(), map.height(), map.channels(),
                map.channels() == 1 ? "" : "s");
    std::printf("crs         %s%s\n", map.crs().Name().c_str(),
                authority.empty() ? "" : (" (" + authority + ")").c_str());
    std::printf("resolution  %.4f m/px (x %.4f, y %.4f, at the map centre)\n",
                map.meters_per_pixel(), resolution.x, resolution.y);
    std::printf("extent      lat %.7f .. %.7f, lon %.7f .. %.7f (%.0f m x %.0f m)\n",
                extent.min_lat, extent.max_lat, extent.min_lon, extent.max_lon, width_m, height_m);
    if (map.tile_count() > 0) {
      std::vector<std::string> missing;
      for (const std::string& tile : map.missing_tiles()) {
        missing.push_back(std::filesystem::path(tile).filename().string());
      }
      std::printf("tiles       %d listed, %zu missing (holes in the map)%s%s\n", map.tile_count(),
                  missing.size(), missing.empty() ? "" : ": ", Join(missing).c_str());
    }
    std::printf("gdal cache  %lld MiB (GDAL_CACHEMAX to change it)\n", SetToolGdalCache() >> 20);
    return 0;
  };
}

}  // namespace glvl::apps
