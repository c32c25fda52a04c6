#include "libglvl/simulation/camera_pose.h"

#include <algorithm>
#include <cmath>

#include "libglvl/util/check.h"

namespace glvl {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

// Distorted radius of ideal radius r, and its derivative.
double DistortRadius(const Camera& camera, double r) {
  const double r2 = r * r;
  return r * (1 + camera.k1 * r2 + camera.k2 * r2 * r2);
}
double DistortRadiusSlope(const Camera& camera, double r) {
  const double r2 = r * r;
  return 1 + 3 * camera.k1 * r2 + 5 * camera.k2 * r2 * r2;
}

// The ideal radius whose distorted radius is `rd` (safeguarded Newton inside a bracket).
double UndistortRadius(const Camera& camera, double rd) {
  if (rd == 0 || !camera.HasDistortion()) return rd;
  double lo = 0, hi = rd;
  for (int i = 0; i < 64 && DistortRadius(camera, hi) < rd; ++i) hi *= 2;
  double r = rd;
  for (int i = 0; i < 100; ++i) {
    const double f = DistortRadius(camera, r) - rd;
    if (f < 0) {
      lo = r;
    } else {
      hi = r;
    }
    const double slope = DistortRadiusSlope(camera, r);
    double next = slope > 0 ? r - f / slope : (lo + hi) / 2;
    if (!(next > lo && next < hi)) next = (lo + hi) / 2;
    if (std::abs(next - r) <= 1e-15 * std::max(1.0, r)) return next;
    r = next;
  }
  return r;
}

}  // namespace

cv::Matx33d WorldFromCamera(const CameraPose& pose) {
  const double p = pose.pitch_deg * kDegree, r = pose.roll_deg * kDegree;
  const double y = -pose.yaw_deg * kDegree;
  const cv::Matx33d rx(1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p));
  const cv::Matx33d ry(std::cos(r), 0, std::sin(r), 0, 1, 0, -std::sin(r), 0, std::cos(r));
  const cv::Matx33d rz(std::cos(y), -std::sin(y), 0, std::sin(y), std::cos(y), 0, 0, 0, 1);
  // Columns: the camera's x, y, z axes when looking horizontally north.
  const cv::Matx33d start(1, 0, 0, 0, 0, 1, 0, -1, 0);
  return rz * ry * rx * start;
}

cv::Point2d PixelToNormalized(const Camera& camera, const cv::Point2d& pixel) {
  const cv::Point2d distorted((pixel.x - camera.cx) / camera.fx, (pixel.y - camera.cy) / camera.fy);
  const double rd = std::hypot(distorted.x, distorted.y);
  if (rd == 0 || !camera.HasDistortion()) return distorted;
  return distorted * (UndistortRadius(camera, rd) / rd);
}

cv::Point2d NormalizedToPixel(const Camera& camera, const cv::Point2d& normalized) {
  const double r2 = normalized.dot(normalized);
  const double factor = 1 + camera.k1 * r2 + camera.k2 * r2 * r2;
  return {camera.fx * normalized.x * factor + camera.cx,
          camera.fy * normalized.y * factor + camera.cy};
}

bool DistortionIsMonotonic(const Camera& camera) {
  if (!camera.HasDistortion()) return true;
  double rd_max = 0;
  for (const double u : {-0.5, camera.width - 0.5}) {
    for (const double v : {-0.5, camera.height - 0.5}) {
      rd_max =
          std::max(rd_max, std::hypot((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy));
    }
  }
  // Walk out from the centre until the distorted radius reaches the farthest corner.
  const int kSteps = 4000;
  const double step = rd_max / 1000;
  for (int i = 0; i <= kSteps; ++i) {
    const double r = i * step;
    if (DistortRadiusSlope(camera, r) <= 0) return false;
    if (DistortRadius(camera, r) >= rd_max) return true;
  }
  return false;
}

PoseGeometry::PoseGeometry(const Camera& camera, const CameraPose& pose)
    : camera_(camera), pose_(pose), enu_(pose.position), world_from_camera_(WorldFromCamera(pose)) {
  GLVL_CHECK_ARG(pose.height_m > 0 && std::isfinite(pose.height_m),
                 "CameraPose.height_m = " << pose.height_m << ", must be > 0");
}

std::optional<cv::Point2d> PoseGeometry::NormalizedToGround(const cv::Point2d& normalized) const {
  const cv::Vec3d ray = world_from_camera_ * cv::Vec3d(normalized.x, normalized.y, 1.0);
  if (!(ray[2] < -1e-12)) return std::nullopt;
  const double t = pose_.height_m / -ray[2];
  return cv::Point2d(t * ray[0], t * ray[1]);
}

std::optional<LatLon> PoseGeometry::PixelToWgs84(const cv::Point2d& pixel) const {
  const std::optional<cv::Point2d> ground = NormalizedToGround(PixelToNormalized(camera_, pixel));
  if (!ground) return std::nullopt;
  return enu_.Reverse(*ground);
}

std::optional<cv::Point2d> PoseGeometry::Wgs84ToPixel(const LatLon& position) const {
  const cv::Point2d ground = enu_.Forward(position);
  const cv::Vec3d ray = world_from_camera_.t() * cv::Vec3d(ground.x, ground.y, -pose_.height_m);
  if (!(ray[2] > 1e-12)) return std::nullopt;
  return NormalizedToPixel(camera_, {ray[0] / ray[2], ray[1] / ray[2]});
}

std::optional<LatLon> PixelToWgs84(const Camera& camera, const CameraPose& pose,
                                   const cv::Point2d& pixel) {
  return PoseGeometry(camera, pose).PixelToWgs84(pixel);
}

LatLon FrameCentre(const Camera& camera, const CameraPose& pose) {
  const std::optional<LatLon> centre = PixelToWgs84(camera, pose, {camera.cx, camera.cy});
  GLVL_CHECK_ARG(centre.has_value(), "camera pose with pitch "
                                         << pose.pitch_deg << " deg and roll " << pose.roll_deg
                                         << " deg looks above the horizon: no ground point");
  return *centre;
}

}  // namespace glvl
