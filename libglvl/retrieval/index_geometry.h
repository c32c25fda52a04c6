// IndexGeometry: every conversion between index pixels and map pixels, in one place.
//
// An index reads the map at its own resolution: `scale` map pixels per index pixel (below 1 for
// an index read finer than the map). Both planes use glvl's pixel convention (see Features), so
// index pixel p covers map pixels ((p + 0.5) * scale - 0.5) +- scale / 2.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace glvl {

class IndexGeometry {
 public:
  IndexGeometry() = default;
  explicit IndexGeometry(double map_pixels_per_index_pixel);

  // Map pixels per index pixel.
  double scale() const { return scale_; }

  // The whole index plane, as one uniform scale: what the Localizer's homographies map frames to.
  cv::Point2d MapFromIndex(const cv::Point2d& index_pixel) const;
  cv::Point2d IndexFromMap(const cv::Point2d& map_pixel) const;
  cv::Matx33d MapFromIndexMatrix() const;

  // A window of the map read at the index resolution: its size in pixels (the window's size /
  // scale, rounded, at least 1), so each window has its own exact scale, close to scale().
  cv::Size ReadSize(const cv::Rect& map_window) const;
  // Keypoints detected in `map_window` read at ReadSize(map_window), moved to map pixels with
  // that window's exact scale; their sizes scale with it.
  void ToMapPixels(const cv::Rect& map_window, std::vector<cv::KeyPoint>* keypoints) const;
  // The map pixels whose centres fall in `map_window`, as read pixels of `read_window` (which
  // holds it) read at ReadSize(read_window): the part of the read that belongs to the inner window.
  cv::Rect ReadPixelsOf(const cv::Rect& map_window, const cv::Rect& read_window) const;

 private:
  double scale_ = 1;
};

// The extent a window's features cover, in map pixels (glvl convention, see Features::extent).
cv::Rect2d WindowExtent(const cv::Rect& map_window);

}  // namespace glvl
