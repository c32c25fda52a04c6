// Synthetic geo-referenced maps and views with exactly known truth, for tests.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "libglvl/georef/geo_map.h"

namespace glvl {

// Writes a textured colour map of `size` pixels at `meters_per_pixel` as a GeoTIFF at `path`, in
// UTM zone 35N (EPSG:32635) with its top-left corner at (300000 E, 6700000 N), near Turku, and
// opens it. The same seed gives the same map.
GeoMap WriteSyntheticMap(const std::string& path, cv::Size size, double meters_per_pixel,
                         std::uint64_t seed);

// Writes a `size` px single-band GeoTIFF at `path`, tiled 256 x 256 and sparse (SPARSE_OK): only
// the 256-aligned `block` gets (random, non-zero) pixels, every other block is never written, as
// in a huge, mostly empty map. Same georeference as WriteSyntheticMap() at 0.5 m/px. Opens it.
GeoMap WriteSparseMap(const std::string& path, cv::Size size, const cv::Rect& block);

// Writes, into folder `dir`, a tile set (tiles.csv) of two 400 x 400 px tiles side by side, at
// about 0.5 m/px: "a.png" (a synthetic map) and "b.png", which is missing, a hole. Opens it: an
// 800 x 400 px map whose right half has no data.
GeoMap WriteTileSetWithHole(const std::string& dir);

// The homography map_from_frame of a nadir camera: the frame (of `frame_size`) is centred on map
// pixel `centre`, one frame pixel covers `map_pixels_per_frame_pixel` map pixels, and the frame's
// up edge points `heading_deg` clockwise from the map's up. `perspective` (e.g. 1e-4) adds a
// projective term, as a tilted camera sees.
cv::Matx33d NadirMapFromFrame(cv::Size frame_size, cv::Point2d centre,
                              double map_pixels_per_frame_pixel, double heading_deg,
                              double perspective = 0);

// Renders the frame that `map_from_frame` describes (bicubic, BGR).
cv::Mat RenderView(const GeoMap& map, const cv::Matx33d& map_from_frame, cv::Size frame_size);

}  // namespace glvl
