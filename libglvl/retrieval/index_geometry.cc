#include "libglvl/retrieval/index_geometry.h"

#include <algorithm>
#include <cmath>

#include "libglvl/util/check.h"

namespace glvl {

IndexGeometry::IndexGeometry(double map_pixels_per_index_pixel)
    : scale_(map_pixels_per_index_pixel) {
  GLVL_CHECK_ARG(std::isfinite(scale_) && scale_ > 0,
                 "IndexGeometry: " << scale_ << " map pixels per index pixel, must be > 0");
}

cv::Point2d IndexGeometry::MapFromIndex(const cv::Point2d& p) const {
  return {(p.x + 0.5) * scale_ - 0.5, (p.y + 0.5) * scale_ - 0.5};
}

cv::Point2d IndexGeometry::IndexFromMap(const cv::Point2d& p) const {
  return {(p.x + 0.5) / scale_ - 0.5, (p.y + 0.5) / scale_ - 0.5};
}

cv::Matx33d IndexGeometry::MapFromIndexMatrix() const {
  return {scale_, 0, 0.5 * scale_ - 0.5, 0, scale_, 0.5 * scale_ - 0.5, 0, 0, 1};
}

cv::Size IndexGeometry::ReadSize(const cv::Rect& window) const {
  return {std::max(1, static_cast<int>(std::lround(window.width / scale_))),
          std::max(1, static_cast<int>(std::lround(window.height / scale_)))};
}

void IndexGeometry::ToMapPixels(const cv::Rect& window,
                                std::vector<cv::KeyPoint>* keypoints) const {
  const cv::Size read = ReadSize(window);
  const double sx = static_cast<double>(window.width) / read.width;
  const double sy = static_cast<double>(window.height) / read.height;
  for (cv::KeyPoint& keypoint : *keypoints) {
    keypoint.pt.x = static_cast<float>(window.x + (keypoint.pt.x + 0.5) * sx - 0.5);
    keypoint.pt.y = static_cast<float>(window.y + (keypoint.pt.y + 0.5) * sy - 0.5);
    keypoint.size *= static_cast<float>(sx);
  }
}

cv::Rect IndexGeometry::ReadPixelsOf(const cv::Rect& inner, const cv::Rect& read_window) const {
  const cv::Size read = ReadSize(read_window);
  const double sx = static_cast<double>(read_window.width) / read.width;
  const double sy = static_cast<double>(read_window.height) / read.height;
  // Read pixel u's centre is map x = read_window.x + (u + 0.5) * sx - 0.5: inside the inner
  // window's pixels when it is in [inner.x - 0.5, inner.x + inner.width - 0.5).
  const auto first = [](double start, double s) {
    return std::max(0, static_cast<int>(std::ceil(start / s - 0.5)));
  };
  const int x0 = first(inner.x - read_window.x, sx);
  const int y0 = first(inner.y - read_window.y, sy);
  const int x1 = std::min(read.width, first(inner.x + inner.width - read_window.x, sx));
  const int y1 = std::min(read.height, first(inner.y + inner.height - read_window.y, sy));
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

cv::Rect2d WindowExtent(const cv::Rect& window) {
  return {window.x - 0.5, window.y - 0.5, static_cast<double>(window.width),
          static_cast<double>(window.height)};
}

}  // namespace glvl
