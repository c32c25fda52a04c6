#include "libglvl/camera/camera.h"

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "libglvl/util/check.h"

namespace glvl {

bool Camera::IsValid(std::string* error) const {
  GLVL_REQUIRE(width > 0 && height > 0, "Camera size", width << " x " << height, "positive");
  GLVL_REQUIRE(fx > 0 && fy > 0, "Camera.fx", fx << ", fy = " << fy, "> 0 (pixels)");
  GLVL_REQUIRE(cx >= -0.5 && cx <= width - 0.5 && cy >= -0.5 && cy <= height - 0.5,
               "Camera principal point", "(" << cx << ", " << cy << ")",
               "inside the " << width << " x " << height << " image");
  GLVL_REQUIRE(std::isfinite(k1) && std::isfinite(k2), "Camera.k1, k2", k1 << ", " << k2,
               "finite");
  return true;
}

Camera Camera::FromConfig(Config& block) {
  Camera camera;
  camera.width = block.Require<int>("width");
  camera.height = block.Require<int>("height");
  camera.fx = block.Require<double>("fx");
  camera.fy = block.Require<double>("fy");
  camera.cx = block.Require<double>("cx");
  camera.cy = block.Require<double>("cy");
  block.Read("k1", &camera.k1);
  block.Read("k2", &camera.k2);
  block.CheckNoUnknownKeys();
  ThrowIfInvalid(camera, block.Where());
  return camera;
}

Camera Camera::Load(const std::string& path) {
  Config config = Config::Load(path);
  return FromConfig(config);
}

Camera Camera::FromFocal35mm(int width, int height, double focal_35mm) {
  GLVL_CHECK_ARG(focal_35mm > 0, "35 mm equivalent focal length " << focal_35mm << ", must be > 0");
  const double diagonal_mm = std::hypot(36.0, 24.0);
  const double focal_px = focal_35mm / diagonal_mm * std::hypot(width, height);
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = focal_px;
  camera.cx = (width - 1) / 2.0;
  camera.cy = (height - 1) / 2.0;
  ThrowIfInvalid(camera);
  return camera;
}

Camera Camera::Resized(int new_width, int new_height) const {
  GLVL_CHECK_ARG(new_width > 0 && new_height > 0,
                 "cannot resize a camera to " << new_width << " x " << new_height);
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  GLVL_CHECK_ARG(std::abs(sx / sy - 1) < 0.01,
                 "camera is " << width << " x " << height << " but the image is " << new_width
                              << " x " << new_height << ": not the same aspect ratio");
  Camera camera = *this;
  camera.width = new_width;
  camera.height = new_height;
  camera.fx = fx * sx;
  camera.fy = fy * sy;
  // Pixel centres: x_new + 0.5 = (x + 0.5) * s.
  camera.cx = (cx + 0.5) * sx - 0.5;
  camera.cy = (cy + 0.5) * sy - 0.5;
  return camera;
}

cv::Matx33d Camera::K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }

cv::Mat Camera::DistortionCoefficients() const { return (cv::Mat_<double>(1, 4) << k1, k2, 0, 0); }

std::vector<cv::Point2d> Camera::Undistort(const std::vector<cv::Point2d>& points) const {
  if (!HasDistortion() || points.empty()) return points;
  const cv::Mat camera_matrix(K());
  std::vector<cv::Point2d> undistorted;
  cv::undistortPoints(points, undistorted, camera_matrix, DistortionCoefficients(), cv::noArray(),
                      camera_matrix);
  return undistorted;
}

void Camera::WriteTo(Config* block) const {
  block->Set("width", width);
  block->Set("height", height);
  block->Set("fx", fx);
  block->Set("fy", fy);
  block->Set("cx", cx);
  block->Set("cy", cy);
  block->Set("k1", k1);
  block->Set("k2", k2);
}

}  // namespace glvl
