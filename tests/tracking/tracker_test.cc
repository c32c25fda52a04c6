#include "libglvl/tracking/tracker.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "libglvl/localization/presets.h"
#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// A 450 x 380 m synthetic map at 0.5 m/px, a SIFT localizer on it, and nadir frames of
// 640 x 480 px at 0.25 m/px (160 x 120 m) flying east.
struct Flight {
  test::TempDir dir;
  GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {900, 760}, 0.5, 33);
  Localizer localizer{(RegisterBuiltinPlugins(), map),
                      ResolveConfig(Config::Parse("preset: sift\n"
                                                  "index: {tiling: {size: 150, stride: 75}}\n"
                                                  "detector: {max_features: 1500}\n"
                                                  "map: {accuracy_m: 0.5}\n"))};
  static constexpr double kMapPerFrame = 0.5;  // map pixels per frame pixel
  const cv::Size size{640, 480};

  cv::Point2d Centre(double east_m, double north_m) const {
    return {200 + east_m / 0.5, 380 - north_m / 0.5};
  }
  cv::Mat View(const cv::Point2d& centre) const {
    return RenderView(map, NadirMapFromFrame(size, centre, kMapPerFrame, 0), size);
  }
  cv::Mat Blank() const { return cv::Mat(size, CV_8UC3, cv::Scalar::all(0)); }
  FrameInput Input(int i) const {
    FrameInput frame;
    frame.name = "frame_" + std::to_string(i);
    Camera camera;
    camera.width = size.width;
    camera.height = size.height;
    camera.fx = camera.fy = 400;  // 0.25 m/px at 100 m
    camera.cx = (size.width - 1) / 2.0;
    camera.cy = (size.height - 1) / 2.0;
    frame.camera = camera;
    frame.meta.rel_alt_m = 100;
    return frame;
  }
  double Error(const Fix& fix, const cv::Point2d& centre) const {
    return GeodesicDistance({fix.lat, fix.lon}, map.PixelToWgs84(centre));
  }
};

TEST_CASE("Tracker: odometry between map fixes, a blackout coasted, a lost track re-localized",
          "[tracking]") {
  Flight f;
  Config config;
  Tracker tracker(f.localizer, TrackingOptions::FromConfig(config));
  // 4 m a frame east; frames 10-13 blank (a short blackout), 22-45 blank (the track is lost).
  const auto blank = [](int i) { return (i >= 10 && i <= 13) || (i >= 22 && i <= 45); };
  std::vector<FrameResult> results;
  for (int i = 0; i < 52; ++i) {
    // During the long blackout the drone also moves 130 m south: no overlap with the frame
    // before it, so the motion across cannot be measured.
    const cv::Point2d centre = f.Centre(4.0 * i, i > 45 ? -70.0 : 60.0);
    results.push_back(tracker.Track(blank(i) ? f.Blank() : f.View(centre), f.Input(i)));
    const FrameResult& r = results.back();
    INFO("frame " << i << ": " << FixSourceName(r.source) << ", " << r.map_status << ", "
                  << r.fix.reason << ", sigma " << r.fix.sigma_m);
    if (r.fix.success) {
      const double error = f.Error(r.fix, centre);
      INFO("error " << error << " m");
      CHECK(error < std::max(1.0, 3 * r.fix.sigma_m));  // never confidently wrong
      if (!blank(i)) CHECK(error < 2.0);
    }
  }
  CHECK(results[0].map_status == "track started");
  for (int i = 1; i <= 4; ++i) {
    CHECK(results[i].source == FixSource::kOdometry);
    CHECK(results[i].map_status == "not searched");
  }
  CHECK(results[5].map_searched);  // map_interval 5
  CHECK(results[5].map_status == "used");
  CHECK(results[5].source == FixSource::kMap);
  for (int i = 10; i <= 13; ++i) {
    CHECK(results[i].source == FixSource::kPredicted);
    CHECK(results[i].fix.sigma_m > results[i - 1].fix.sigma_m);
  }
  // The first frame after it matches the last one before it: the motion resumes across.
  CHECK(results[14].source == FixSource::kOdometry);
  // The long blackout: the sigma passes lost_sigma_m; frames then report why, until the first
  // frame after it finds the map again (the search widened to the whole map).
  CHECK(results[45].source == FixSource::kNone);
  CHECK_FALSE(results[45].fix.success);
  CHECK(results[45].fix.reason.rfind("lost: the track's sigma ", 0) == 0);
  CHECK(results[46].map_status == "track resumed");
  CHECK(results[46].source == FixSource::kMap);
  CHECK(tracker.tracking());
  tracker.Reset();
  CHECK_FALSE(tracker.tracking());
  // A new flight: its first frame starts a track of its own.
  const FrameResult again = tracker.Track(f.View(f.Centre(0, 60)), f.Input(0));
  CHECK(again.map_status == "track started");
  CHECK(again.source == FixSource::kMap);
}

TEST_CASE("Tracker: map fixes inconsistent with the track are gated, then reset it",
          "[tracking]") {
  Flight f;
  Config config = Config::Parse("tracking: {map_interval: 1, min_search_radius_m: 250}\n");
  Tracker tracker(f.localizer, TrackingOptions::FromConfig(config));
  // Six frames, then a jump of 170 m east that the odometry cannot see (no overlap): the track
  // coasts on, and the map fixes 170 m ahead of it are gated until the third resets the track.
  std::vector<FrameResult> results;
  std::vector<cv::Point2d> centres;
  for (int i = 0; i < 10; ++i) {
    centres.push_back(f.Centre(4.0 * i + (i >= 6 ? 170 : 0), 20.0));
    results.push_back(tracker.Track(f.View(centres.back()), f.Input(i)));
  }
  for (int i = 0; i < 10; ++i) {
    UNSCOPED_INFO("frame " << i << ": " << FixSourceName(results[i].source) << ", "
                           << results[i].map_status << ", error "
                           << f.Error(results[i].fix, centres[i]));
  }
  for (int i = 0; i < 6; ++i) CHECK(f.Error(results[i].fix, centres[i]) < 1.0);
  CHECK(results[6].source == FixSource::kPredicted);
  CHECK(results[6].map_status.rfind("gated: 17", 0) == 0);  // "gated: 17x m from the track ..."
  CHECK(results[6].map_status.find("tracking.gate_risk 0.001") != std::string::npos);
  CHECK(results[7].source == FixSource::kOdometry);
  CHECK(results[7].map_status.rfind("gated: ", 0) == 0);
  CHECK(results[8].map_status == "track reset: 3 trusted map fixes in a row disagreed with it");
  CHECK(f.Error(results[8].fix, centres[8]) < 1.0);
  CHECK(f.Error(results[9].fix, centres[9]) < 1.0);
  CHECK(results[9].map_status == "used");
}

TEST_CASE("Tracker: a local search's fit with too few inliers is not trusted", "[tracking]") {
  Flight f;
  // Every fit of this map has far fewer than 100,000 inliers: the first, a cold search, starts
  // the track; the local searches after it are refused, and the track goes on by odometry.
  Config config = Config::Parse("tracking: {map_interval: 1, local_min_inliers: 100000}\n");
  Tracker tracker(f.localizer, TrackingOptions::FromConfig(config));
  std::vector<FrameResult> results;
  for (int i = 0; i < 4; ++i) {
    const cv::Point2d centre = f.Centre(4.0 * i, 20.0);
    results.push_back(tracker.Track(f.View(centre), f.Input(i)));
    INFO("frame " << i << ": " << results.back().map_status);
    CHECK(f.Error(results.back().fix, centre) < 1.0);
  }
  CHECK(results[0].map_status == "track started");
  for (int i = 1; i < 4; ++i) {
    CHECK(results[i].map_searched);
    CHECK(results[i].source == FixSource::kOdometry);
    CHECK(results[i].map_fix.rejected);
    CHECK_THAT(results[i].map_status,
               Catch::Matches("not trusted: [0-9]+ inliers in a local search, fewer than "
                              "tracking.local_min_inliers 100000"));
  }
  // With the bar at 0 the same searches are used.
  config = Config::Parse("tracking: {map_interval: 1, local_min_inliers: 0}\n");
  Tracker unbarred(f.localizer, TrackingOptions::FromConfig(config));
  unbarred.Track(f.View(f.Centre(0, 20.0)), f.Input(0));
  CHECK(unbarred.Track(f.View(f.Centre(4.0, 20.0)), f.Input(1)).map_status == "used");
}

TEST_CASE("Tracker: a coast turns with the compass", "[tracking]") {
  Flight f;
  // East at 4 m a frame with the camera's up edge east (yaw 90), then a blackout of 4 frames in
  // which the drone turns north (yaw 0) and flies on.
  const auto centre = [](int i) {
    return i <= 5 ? cv::Point2d(4.0 * i, 40) : cv::Point2d(20, 40 + 4.0 * (i - 5));
  };
  for (const bool compass : {false, true}) {
    Config config;
    Tracker tracker(f.localizer, TrackingOptions::FromConfig(config));
    double worst = 0;
    for (int i = 0; i <= 9; ++i) {
      const double yaw = i <= 5 ? 90 : 0;
      const cv::Point2d at = f.Centre(centre(i).x, centre(i).y);
      FrameInput input = f.Input(i);
      if (compass) input.meta.yaw_deg = yaw;
      const bool blank = i >= 6;
      const cv::Mat view =
          blank ? f.Blank()
                : RenderView(f.map, NadirMapFromFrame(f.size, at, Flight::kMapPerFrame, yaw),
                             f.size);
      const FrameResult r = tracker.Track(view, input);
      REQUIRE(r.fix.success);
      if (blank) {
        CHECK(r.source == FixSource::kPredicted);
        worst = std::max(worst, f.Error(r.fix, at));
      }
    }
    INFO("compass " << compass << ": worst coast error " << worst << " m");
    // Without the compass the coast goes on east: 4 * sqrt(2) m off after one frame, 16 * sqrt(2)
    // after four; with it, the velocity turns north with the drone.
    CHECK((compass ? worst < 3 : worst > 15));
  }
}

TEST_CASE("Tracker: a track starts from a tight position prior before any map fix",
          "[tracking]") {
  Flight f;
  // A map whose area the frames do not show (a map that never matches), the frames' own
  // synthetic ground elsewhere: only the prior and the motion can place them.
  test::TempDir other;
  const GeoMap elsewhere = WriteSyntheticMap(other.File("map.tif"), {900, 760}, 0.5, 99);
  const Localizer blind(elsewhere,
                        ResolveConfig(Config::Parse("preset: sift\n"
                                                    "index: {tiling: {size: 150, stride: 75}}\n")));
  Config config;
  Tracker tracker(blind, TrackingOptions::FromConfig(config));
  for (int i = 0; i < 6; ++i) {
    const cv::Point2d at = f.Centre(4.0 * i, 40);
    FrameInput input = f.Input(i);
    input.meta.yaw_deg = 0;
    if (i == 0) {  // the last GNSS fix: 2 m east of the truth, sigma 3 m
      const LatLon gnss = GeodesicDestination(elsewhere.PixelToWgs84(at), 90, 2);
      input.meta.prior_lat = gnss.lat;
      input.meta.prior_lon = gnss.lon;
      input.meta.prior_radius_m = 9;
    }
    const FrameResult r = tracker.Track(f.View(at), input);
    INFO("frame " << i << ": " << FixSourceName(r.source) << ", " << r.map_status << ", "
                  << r.fix.reason);
    REQUIRE(r.fix.success);
    CHECK(r.source == (i == 0 ? FixSource::kPrior : FixSource::kOdometry));
    // The views are of the first map's ground, placed by the prior on the second's pixels.
    const double error = GeodesicDistance({r.fix.lat, r.fix.lon}, elsewhere.PixelToWgs84(at));
    CHECK(error < std::max(2.5, 3 * r.fix.sigma_m));
    CHECK(r.fix.sigma_m >= 3.0);
    if (i == 0) CHECK(r.map_searched);  // the first search is local, around the prior
  }
  // A prior too loose to track (sigma 333 m) does not start a track.
  Tracker loose(blind, TrackingOptions::FromConfig(config));
  FrameInput input = f.Input(0);
  input.meta.yaw_deg = 0;
  input.meta.prior_lat = 60.4;
  input.meta.prior_lon = 22.3;
  input.meta.prior_radius_m = 1000;
  CHECK(loose.Track(f.View(f.Centre(0, 40)), input).source == FixSource::kNone);
}

TEST_CASE("NadirMapFromFrame: the inverse of MapFramePose for a nadir view", "[tracking]") {
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {400, 300}, 0.5, 1);
  const FramePose pose{map.PixelToWgs84({210.5, 140.25}), 33.0};
  const cv::Point2d centre(319.5, 239.5);
  const cv::Matx33d h = NadirMapFromFrame(map, pose, 0.2, centre);
  const FramePose back = MapFramePose(map, h, centre);
  CHECK(GeodesicDistance(back.position, pose.position) < 1e-6);
  CHECK(back.heading_deg == Approx(33.0).margin(1e-6));
  CHECK(HomographyScale(h, centre) * map.meters_per_pixel() == Approx(0.2));
}

TEST_CASE("TrackingOptions: config errors name the key", "[tracking]") {
  RegisterBuiltinPlugins();
  Config config = Config::Parse("tracking: {map_interval: 0}\n", "run.yaml");
  GLVL_CHECK_THROWS(TrackingOptions::FromConfig(config), std::invalid_argument,
                    "run.yaml: tracking: TrackingOptions.map_interval = 0, must be >= 1");
  config = Config::Parse("tracking: {local_min_inliers: -1}\n", "run.yaml");
  GLVL_CHECK_THROWS(TrackingOptions::FromConfig(config), std::invalid_argument,
                    "TrackingOptions.local_min_inliers = -1, must be >= 0 (0: none)");
  config = Config::Parse("tracking: {gate: 3}\n", "run.yaml");
  GLVL_CHECK_THROWS(TrackingOptions::FromConfig(config), std::invalid_argument,
                    "run.yaml: tracking: unknown key 'gate'");
  config = Config::Parse("tracking: {odometry: {detector: {name: nope}}}\n", "run.yaml");
  const TrackingOptions options = TrackingOptions::FromConfig(config);
  GLVL_CHECK_THROWS(FrameOdometry{options.odometry}, std::invalid_argument, "nope");
}

}  // namespace
}  // namespace glvl
