#include "libglvl/tracking/frame_odometry.h"

#include <stdexcept>

#include "libglvl/testing/synthetic_map.h"
#include "libglvl/tracking/tracker.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("FrameOdometry: the motion between two views is their relative homography",
          "[tracking]") {
  RegisterBuiltinPlugins();
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {900, 760}, 0.5, 5);
  const cv::Size size(640, 480);
  const cv::Matx33d first = NadirMapFromFrame(size, {400, 380}, 0.4, 20);
  const cv::Matx33d second = NadirMapFromFrame(size, {418.5, 371.25}, 0.41, 26);
  Config config;
  FrameOdometry odometry(OdometryOptions::FromConfig(config));
  const FrameMotion none = odometry.Next(RenderView(map, first, size), std::nullopt);
  CHECK_FALSE(none.success);
  CHECK(none.reason == "no previous frame to match");
  CHECK(odometry.last_frame_kept());
  // A blank frame between them: no motion, and the first frame stays the reference.
  const FrameMotion blank = odometry.Next(cv::Mat(size, CV_8UC3, cv::Scalar::all(0)), {});
  CHECK_FALSE(blank.success);
  CHECK(blank.reason == "no features in the frame (blank)");
  CHECK_FALSE(odometry.last_frame_kept());
  const FrameMotion motion = odometry.Next(RenderView(map, second, size), std::nullopt);
  INFO(motion.reason);
  REQUIRE(motion.success);
  CHECK(motion.inliers >= 100);
  const cv::Matx33d expected = first.inv() * second;  // second frame -> first frame
  for (const cv::Point2d p : {cv::Point2d(319.5, 239.5), cv::Point2d(50, 60),
                              cv::Point2d(600, 420)}) {
    CHECK(cv::norm(ApplyHomography(motion.previous_from_current, p) -
                   ApplyHomography(expected, p)) < 1.0);
  }
  odometry.Reset();
  CHECK_FALSE(odometry.Next(RenderView(map, second, size), std::nullopt).success);
  // A view of elsewhere does not match.
  const FrameMotion far =
      odometry.Next(RenderView(map, NadirMapFromFrame(size, {750, 150}, 0.3, 0), size), {});
  CHECK_FALSE(far.success);
  CHECK(far.reason.rfind("no motion from the previous frame: ", 0) == 0);
}

TEST_CASE("OdometryOptions: config errors name the key", "[tracking]") {
  RegisterBuiltinPlugins();
  Config config = Config::Parse("max_size: 10\n", "run.yaml");
  GLVL_CHECK_THROWS(OdometryOptions::FromConfig(config), std::invalid_argument,
                    "OdometryOptions.max_size = 10, must be >= 64");
  config = Config::Parse("max_sise: 10\n", "run.yaml");
  GLVL_CHECK_THROWS(OdometryOptions::FromConfig(config), std::invalid_argument,
                    "unknown key 'max_sise'");
  // A detector block without a name keeps the default plugin and takes its keys.
  config = Config::Parse("detector: {max_features: 500}\n", "run.yaml");
  OdometryOptions options = OdometryOptions::FromConfig(config);
  CHECK(options.detector.Get<std::string>("name", "") == "orb");
  CHECK(options.detector.Get<int>("max_features", 0) == 500);
  CHECK(options.ransac.min_inliers == 20);
}

TEST_CASE("TrackingOptions: odometry's RANSAC block is read over its own defaults", "[tracking]") {
  Config config = Config::Parse("tracking:\n  odometry:\n    ransac: {threshold_px: 2}\n");
  const TrackingOptions tracking = TrackingOptions::FromConfig(config);
  CHECK(tracking.odometry.ransac.threshold_px == 2);
  CHECK(tracking.odometry.ransac.min_inliers == OdometryOptions::DefaultRansac().min_inliers);
  CHECK(config.Block("tracking").Block("odometry").Block("ransac").Require<int>("min_inliers") ==
        20);
}

}  // namespace
}  // namespace glvl
