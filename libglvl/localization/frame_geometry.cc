// The pose a frame -> map homography gives, and the frame's camera and centre (localizer.h).
#include <cmath>

#include "libglvl/estimators/homography.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/util/check.h"

namespace glvl {

FramePose MapFramePose(const GeoMap& map, const cv::Matx33d& map_from_frame,
                       const cv::Point2d& centre) {
  const cv::Point2d centre_map = ApplyHomography(map_from_frame, centre);
  FramePose pose;
  pose.position = map.PixelToWgs84(centre_map);
  // The mapped turn of the frame's up edge, from the map's up, plus the map's up azimuth there.
  const LatLon north_of = map.PixelToWgs84(centre_map + cv::Point2d(0, -10));
  pose.heading_deg = std::fmod(
      GeodesicAzimuth(pose.position, north_of) + ImageRotationDeg(map_from_frame, centre) + 720.0,
      360.0);
  return pose;
}

cv::Matx33d NadirMapFromFrame(const GeoMap& map, const FramePose& pose, double frame_mpp,
                              const cv::Point2d& centre) {
  const cv::Point2d at = map.Wgs84ToPixel(pose.position);
  const double map_up = GeodesicAzimuth(pose.position, map.PixelToWgs84(at + cv::Point2d(0, -10)));
  // Turned clockwise (y down) by the heading less the map's up there, scaled, moved onto `at`.
  const double t = (pose.heading_deg - map_up) * CV_PI / 180;
  const double s = frame_mpp / map.meters_per_pixel();
  const cv::Matx33d to_origin(1, 0, -centre.x, 0, 1, -centre.y, 0, 0, 1);
  const cv::Matx33d turn(s * std::cos(t), -s * std::sin(t), 0, s * std::sin(t), s * std::cos(t),
                         0, 0, 0, 1);
  const cv::Matx33d move(1, 0, at.x, 0, 1, at.y, 0, 0, 1);
  return move * turn * to_origin;
}

std::optional<Camera> FrameCamera(const FrameInput& frame, const cv::Size& size) {
  if (frame.camera) return frame.camera->Resized(size.width, size.height);  // itself at its size
  if (frame.meta.focal_35mm) {
    return Camera::FromFocal35mm(size.width, size.height, *frame.meta.focal_35mm);
  }
  return std::nullopt;
}

cv::Point2d PrincipalPoint(const std::optional<Camera>& camera, const cv::Size& size) {
  if (!camera) return {(size.width - 1) / 2.0, (size.height - 1) / 2.0};
  const Camera resized = camera->Resized(size.width, size.height);  // itself at its own size
  return {resized.cx, resized.cy};
}

}  // namespace glvl
