#include "libglvl/georef/tiling.h"

#include <algorithm>
#include <cmath>

#include "libglvl/util/check.h"

namespace glvl {

bool TilingOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(size > 0, "TilingOptions.size", size, "> 0");
  GLVL_REQUIRE(stride > 0 && stride <= size, "TilingOptions.stride", stride,
               "> 0 and <= size (" << size << ") so that patches cover the map");
  return true;
}

void Bind(Config& block, TilingOptions* o) {
  block.Read("size", &o->size);
  block.Read("stride", &o->stride);
  ReadEnum(block, "unit", &o->unit, kTileUnitNames);
}

TilingOptions TilingOptions::FromConfig(Config& block) { return ReadOptions<TilingOptions>(block); }

Config TilingOptions::ToConfig() const { return WriteOptions(*this); }

bool Patch::Contains(const cv::Point2d& pixel) const {
  return pixel.x >= window.x - 0.5 && pixel.x < window.x + window.width - 0.5 &&
         pixel.y >= window.y - 0.5 && pixel.y < window.y + window.height - 0.5;
}

namespace {
// Origins along one axis of `length` pixels for patches of `size` with `stride`.
std::vector<int> Origins(int length, int size, int stride) {
  if (size >= length) return {0};
  std::vector<int> origins;
  for (int origin = 0; origin + size < length; origin += stride) origins.push_back(origin);
  origins.push_back(length - size);  // end on the edge
  return origins;
}
}  // namespace

std::vector<Patch> TileMap(const GeoMap& map, const TilingOptions& options) {
  ThrowIfInvalid(options);
  const double pixels_per_unit =
      options.unit == TileUnit::kMeters ? 1.0 / map.meters_per_pixel() : 1.0;
  const int size = std::max(1, static_cast<int>(std::lround(options.size * pixels_per_unit)));
  const int stride = std::max(1, static_cast<int>(std::lround(options.stride * pixels_per_unit)));
  const std::vector<int> xs = Origins(map.width(), size, stride);
  const std::vector<int> ys = Origins(map.height(), size, stride);
  std::vector<Patch> patches;
  for (std::size_t r = 0; r < ys.size(); ++r) {
    for (std::size_t c = 0; c < xs.size(); ++c) {
      Patch patch;
      patch.id = static_cast<int>(patches.size());
      patch.row = static_cast<int>(r);
      patch.col = static_cast<int>(c);
      patch.window =
          cv::Rect(xs[c], ys[r], std::min(size, map.width()), std::min(size, map.height()));
      const cv::Rect& w = patch.window;
      patch.centre = map.PixelToWgs84({w.x + (w.width - 1) / 2.0, w.y + (w.height - 1) / 2.0});
      const double left = w.x - 0.5, top = w.y - 0.5;
      const double right = w.x + w.width - 0.5, bottom = w.y + w.height - 0.5;
      patch.corners = {map.PixelToWgs84({left, top}), map.PixelToWgs84({right, top}),
                       map.PixelToWgs84({right, bottom}), map.PixelToWgs84({left, bottom})};
      patches.push_back(patch);
    }
  }
  return patches;
}

}  // namespace glvl
