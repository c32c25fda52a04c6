// Change of the scene since the map was made: regions pasted with a new surface or recoloured,
// and a season-like colour shift.
//
// Regions live on the ground: the flight area is cut into 100 m cells (in its LocalEnu frame) and
// each cell's regions are drawn from a generator seeded with the seed and the cell, so every
// frame that sees a cell shows the same regions, whatever the order or number of frames.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/simulation/simulation_options.h"

namespace glvl {

// One changed region on the ground.
struct ChangeRegion {
  // Outline, metres (east, north) in the flight area frame.
  std::vector<cv::Point2d> outline;
  // Pasted: filled with `colour` (BGR, 0..255); a roof with a ridge has a second half in
  // `second_colour`, split along its long axis. Recoloured: pixels scaled by `gain` (per channel).
  bool recolour = false;
  cv::Scalar colour;
  cv::Scalar second_colour;
  bool has_ridge = false;
  std::vector<cv::Point2d> second_outline;
  cv::Vec3d gain{1, 1, 1};
};

class SceneChange {
 public:
  // `area` is the flight area frame; `map` converts ground points to map pixels.
  SceneChange(const GeoMap& map, const LocalEnu& area, const ChangeOptions& options, int seed);

  // True when there are regions to draw (regions_per_km2 > 0).
  bool has_regions() const { return options_.regions_per_km2 > 0; }
  bool has_season() const { return options_.season_shift > 0; }

  // The regions of the cells that overlap the rectangle [min, max] (east, north metres).
  std::vector<ChangeRegion> RegionsIn(const cv::Point2d& min, const cv::Point2d& max) const;

  // Draws the regions on `patch` (BGR, 8-bit), a read of the map window `window` at the patch's
  // size (GeoMap::Read's pixel mapping).
  void ApplyToPatch(const cv::Rect& window, cv::Mat* patch) const;

  // The season-like colour shift, in place on a BGR 8-bit image.
  void ApplySeason(cv::Mat* image) const;

 private:
  GeoMap map_;
  LocalEnu area_;
  ChangeOptions options_;
  int seed_;
  double season_red_ = 0;    // per-flight variation of the season's hue
  double season_fade_ = 0;   // per-flight loss of saturation
  double season_light_ = 0;  // per-flight brightness change
};

}  // namespace glvl
