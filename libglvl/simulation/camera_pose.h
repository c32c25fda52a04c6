// CameraPose and the simulator's frame conventions: where a camera is, how it is turned, and which
// ground point each pixel sees.
//
// FRAME CONVENTIONS (the one place they are defined for the simulator)
//
// Ground and world. Each pose carries its own world frame: the local east-north-up frame
// (LocalEnu, metres) whose origin is the ground point straight below the camera, `position`.
// The ground is flat: the plane up = 0 of that frame, and the ground point (e, n, 0) is the WGS 84
// point LocalEnu(position).Reverse({e, n}). The camera is at (0, 0, height_m). Defining the world
// per pose makes a pose self-contained: a row of truth.csv (cam_lat, cam_lon, rel_alt_m, yaw,
// pitch, roll) is enough to re-project any pixel exactly. Over a footprint of a few hundred
// metres the plane departs from the ellipsoid by millimetres.
//
// Camera axes. OpenCV's: x to the right of the image, y down the image, z along the optical
// axis. A pixel (u, v) (glvl's convention, (0, 0) = centre of the top-left pixel) is
// (u, v) = (fx x_d + cx, fy y_d + cy) with (x_d, y_d) = distort(x / z, y / z) and OpenCV's radial
// model distort(x, y) = (x, y) (1 + k1 r^2 + k2 r^4), r^2 = x^2 + y^2.
//
// Attitude, degrees, applied like a yaw-roll-pitch gimbal (the mechanical order of DJI gimbals,
// pitch innermost), so that nadir is not a singularity:
//   start: the camera looks horizontally north, image right = east, image down = down
//          (camera x = E, y = -U, z = N);
//   pitch: rotate about the camera's right axis, raising the optical axis by `pitch_deg`:
//          -90 is nadir (straight down), -80 looks 10 deg ahead of nadir, 0 at the horizon;
//   roll:  rotate about the horizontal forward axis by `roll_deg`, positive = the right side of
//          the image goes down, so the optical axis swings to the left (as a belly camera does
//          when an aircraft rolls right);
//   yaw:   rotate about the vertical by `yaw_deg`, clockwise from north seen from above.
//   world_from_camera = Rz(-yaw) Ry(roll) Rx(pitch) [E, -U, N], with Rx, Ry, Rz the right-handed
//   rotations about east, north and up.
// So for a nadir camera (pitch -90, roll 0) image up points to azimuth yaw on the ground and
// image right to yaw + 90: yaw is the heading of FrameMeta and of DJI's GimbalYawDegree, and
// pitch is FrameMeta's pitch_deg (-90 = nadir). The optical axis is acos(cos(pitch + 90)
// cos(roll)) from nadir.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "libglvl/camera/camera.h"
#include "libglvl/georef/geodesy.h"

namespace glvl {

struct CameraPose {
  // WGS 84 of the ground point straight below the camera (the origin of the pose's world).
  LatLon position;
  // Height of the camera above the flat ground, metres (> 0).
  double height_m = 100;
  // Attitude, degrees (see the conventions above).
  double yaw_deg = 0;
  double pitch_deg = -90;
  double roll_deg = 0;
};

// The rotation from camera axes to the pose's east-north-up axes.
cv::Matx33d WorldFromCamera(const CameraPose& pose);

// Ideal (undistorted) normalised image coordinates (x / z, y / z) of a pixel, inverting the
// radial distortion with Newton's method to 1e-14. Requires a distortion that is monotonic over
// the frame (DistortionIsMonotonic()).
cv::Point2d PixelToNormalized(const Camera& camera, const cv::Point2d& pixel);
// The pixel of ideal normalised coordinates (x / z, y / z), distortion applied.
cv::Point2d NormalizedToPixel(const Camera& camera, const cv::Point2d& normalized);
// True when the distorted radius grows monotonically from the principal point out to every
// frame corner, so that each pixel has exactly one ideal position.
bool DistortionIsMonotonic(const Camera& camera);

// A pose's geometry, for many pixels: holds the pose's LocalEnu and rotation.
class PoseGeometry {
 public:
  PoseGeometry(const Camera& camera, const CameraPose& pose);

  const Camera& camera() const { return camera_; }
  const CameraPose& pose() const { return pose_; }
  const LocalEnu& enu() const { return enu_; }
  const cv::Matx33d& world_from_camera() const { return world_from_camera_; }

  // The ground point (east, north) in the pose's world where the ray of ideal normalised
  // coordinates `normalized` meets the ground; nullopt when the ray does not point down.
  std::optional<cv::Point2d> NormalizedToGround(const cv::Point2d& normalized) const;
  // WGS 84 of the ground point seen at `pixel` (distorted image coordinates); nullopt when that
  // pixel sees the sky.
  std::optional<LatLon> PixelToWgs84(const cv::Point2d& pixel) const;
  // The pixel that sees the WGS 84 ground point `position`; nullopt when it is behind the
  // camera. The pixel may lie outside the frame.
  std::optional<cv::Point2d> Wgs84ToPixel(const LatLon& position) const;

 private:
  Camera camera_;
  CameraPose pose_;
  LocalEnu enu_;
  cv::Matx33d world_from_camera_;
};

// WGS 84 of the ground point seen at `pixel` by `camera` at `pose` (see PoseGeometry).
std::optional<LatLon> PixelToWgs84(const Camera& camera, const CameraPose& pose,
                                   const cv::Point2d& pixel);

// The ground point at the frame centre: the ray through the principal point (cx, cy) met with
// the ground. This is truth.csv's lat, lon. Throws std::invalid_argument when the optical axis
// does not point below the horizon.
LatLon FrameCentre(const Camera& camera, const CameraPose& pose);

}  // namespace glvl
