// Camera: a pinhole camera with radial distortion, the frames' intrinsics.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/util/config.h"

namespace glvl {

struct Camera {
  // Image size the intrinsics refer to, in pixels.
  int width = 0;
  int height = 0;
  // Focal lengths and principal point, in pixels (OpenCV convention: (0, 0) = centre of the
  // top-left pixel).
  double fx = 0;
  double fy = 0;
  double cx = 0;
  double cy = 0;
  // Radial distortion, OpenCV's model: x_d = x (1 + k1 r^2 + k2 r^4) in normalised coordinates.
  double k1 = 0;
  double k2 = 0;

  bool IsValid(std::string* error) const;
  // Reads width, height, fx, fy, cx, cy (required) and k1, k2 (default 0) from a block.
  static Camera FromConfig(Config& block);
  // Loads a camera YAML or JSON file (the keys of FromConfig at its top level).
  static Camera Load(const std::string& path);
  // A camera from a focal length in 35 mm equivalent (EXIF FocalLengthIn35mmFilm), which by
  // CIPA DC-008 matches the diagonal of the 36 x 24 mm frame; principal point at the centre.
  static Camera FromFocal35mm(int width, int height, double focal_35mm);

  // The same camera for the image resized to `new_width` x `new_height` (same aspect ratio
  // within 1%, else std::invalid_argument naming both sizes).
  Camera Resized(int new_width, int new_height) const;

  cv::Matx33d K() const;
  // {k1, k2, 0, 0} for OpenCV's undistortion functions.
  cv::Mat DistortionCoefficients() const;
  bool HasDistortion() const { return k1 != 0 || k2 != 0; }
  // `points` (pixels of an image of this camera's size) with the distortion removed, in the same
  // pixels (cv::undistortPoints with P = K); unchanged without distortion.
  std::vector<cv::Point2d> Undistort(const std::vector<cv::Point2d>& points) const;
  void WriteTo(Config* block) const;
};

}  // namespace glvl
