#include "libglvl/simulation/camera_pose.h"

#include <cmath>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

Camera TestCamera(double k1 = 0, double k2 = 0) {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 500;
  camera.cx = 319.5;
  camera.cy = 239.5;
  camera.k1 = k1;
  camera.k2 = k2;
  return camera;
}

CameraPose Pose(double yaw, double pitch, double roll, double height = 100) {
  CameraPose pose;
  pose.position = {60.405, 22.463};
  pose.height_m = height;
  pose.yaw_deg = yaw;
  pose.pitch_deg = pitch;
  pose.roll_deg = roll;
  return pose;
}

TEST_CASE("Camera pose: nadir image up is the heading on the ground", "[simulation]") {
  const Camera camera = TestCamera();
  const double yaw = GENERATE(0.0, 90.0, 200.0);
  const CameraPose pose = Pose(yaw, -90, 0);
  // The principal point sees the point below the camera.
  const LatLon centre = FrameCentre(camera, pose);
  CHECK(GeodesicDistance(centre, pose.position) < 1e-6);
  // 100 px above the centre at 100 m with f = 500 px: 20 m towards the heading.
  const LatLon up = *PixelToWgs84(camera, pose, {camera.cx, camera.cy - 100});
  CHECK(GeodesicDistance(pose.position, up) == Approx(20.0).margin(1e-3));
  CHECK(std::remainder(GeodesicAzimuth(pose.position, up) - yaw, 360.0) ==
        Approx(0.0).margin(0.01));
  const LatLon right = *PixelToWgs84(camera, pose, {camera.cx + 100, camera.cy});
  CHECK(std::remainder(GeodesicAzimuth(pose.position, right) - (yaw + 90), 360.0) ==
        Approx(0.0).margin(0.01));
}

TEST_CASE("Camera pose: pitch looks ahead, positive roll swings the view left", "[simulation]") {
  const Camera camera = TestCamera();
  const double yaw = 30;
  // Pitch -80: the optical axis is 10 deg ahead of nadir.
  const CameraPose pitched = Pose(yaw, -80, 0);
  const LatLon ahead = FrameCentre(camera, pitched);
  CHECK(GeodesicDistance(pitched.position, ahead) ==
        Approx(100 * std::tan(10 * kDegree)).margin(1e-3));
  CHECK(GeodesicAzimuth(pitched.position, ahead) == Approx(yaw).margin(0.01));
  // Roll +10: the right side of the image goes down, the view moves to the left of the heading.
  const CameraPose rolled = Pose(yaw, -90, 10);
  const LatLon left = FrameCentre(camera, rolled);
  CHECK(GeodesicDistance(rolled.position, left) ==
        Approx(100 * std::tan(10 * kDegree)).margin(1e-3));
  CHECK(GeodesicAzimuth(rolled.position, left) == Approx(yaw - 90 + 360).margin(0.01));
  // Both: the optical axis is acos(cos(pitch + 90) cos(roll)) from nadir.
  const CameraPose both = Pose(yaw, -84, 5);
  const double tilt = std::acos(std::cos(6 * kDegree) * std::cos(5 * kDegree));
  CHECK(GeodesicDistance(both.position, FrameCentre(camera, both)) ==
        Approx(100 * std::tan(tilt)).margin(1e-3));
  // The rotation is orthonormal and right-handed.
  const cv::Matx33d r = WorldFromCamera(both);
  CHECK(cv::norm(r * r.t() - cv::Matx33d::eye()) < 1e-12);
  CHECK(cv::determinant(r) == Approx(1.0));
}

TEST_CASE("Camera pose: pixel to ground to pixel round trip with distortion", "[simulation]") {
  const double k1 = GENERATE(0.0, -0.08, 0.05);
  const Camera camera = TestCamera(k1, k1 == 0 ? 0 : 0.01);
  REQUIRE(DistortionIsMonotonic(camera));
  const CameraPose pose = Pose(123, -83, -4, 130);
  const PoseGeometry geometry(camera, pose);
  cv::RNG rng(5);
  double worst = 0, worst_normalized = 0;
  for (int i = 0; i < 200; ++i) {
    const cv::Point2d pixel(rng.uniform(-0.5, 639.5), rng.uniform(-0.5, 479.5));
    const cv::Point2d normalized = PixelToNormalized(camera, pixel);
    worst_normalized =
        std::max(worst_normalized, cv::norm(NormalizedToPixel(camera, normalized) - pixel));
    const std::optional<LatLon> ground = geometry.PixelToWgs84(pixel);
    REQUIRE(ground.has_value());
    worst = std::max(worst, cv::norm(*geometry.Wgs84ToPixel(*ground) - pixel));
  }
  CHECK(worst_normalized < 1e-9);
  CHECK(worst < 1e-6);
}

TEST_CASE("Camera pose: views above the horizon and folding distortion", "[simulation]") {
  const Camera camera = TestCamera();
  GLVL_CHECK_THROWS(FrameCentre(camera, Pose(0, 10, 0)), std::invalid_argument,
                    "looks above the horizon");
  CHECK_FALSE(PixelToWgs84(camera, Pose(0, -10, 0), {camera.cx, 0}).has_value());
  CHECK_FALSE(DistortionIsMonotonic(TestCamera(-0.6, 0)));
  GLVL_CHECK_THROWS(PoseGeometry(camera, Pose(0, -90, 0, -5)), std::invalid_argument,
                    "CameraPose.height_m = -5, must be > 0");
}

}  // namespace
}  // namespace glvl
