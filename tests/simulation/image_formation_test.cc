// Image effects, change since the map and map degradation.
#include <stdexcept>

#include "libglvl/simulation/frame_renderer.h"
#include "libglvl/simulation/image_effects.h"
#include "libglvl/simulation/map_degradation.h"
#include "libglvl/simulation/scene_change.h"
#include "libglvl/simulation/simulator.h"
#include "tests/simulation/simulation_test_util.h"

namespace glvl {
namespace {

ImagingOptions AllOff() {
  Config config = SimulationPreset("clean");
  return SimulationOptions::FromConfig(config).imaging;
}

TEST_CASE("Image effects: each effect changes the frame, deterministically", "[simulation]") {
  const cv::Mat image = test::TexturedImage(160, 120);
  cv::RNG off_rng(1);
  CHECK(cv::norm(ApplyImaging(image, AllOff(), off_rng), image, cv::NORM_INF) == 0);
  const int effect = GENERATE(range(0, 12));
  ImagingOptions options = AllOff();
  switch (effect) {
    case 0:
      options.shadows = 3, options.shadow_strength = 0.5;
      break;
    case 1:
      options.haze = 0.3;
      break;
    case 2:
      options.defocus_sigma_px = 2;
      break;
    case 3:
      options.motion_blur_px = 6;
      break;
    case 4:
      options.exposure_ev = 1;
      break;
    case 5:
      options.vignetting = 0.4;
      break;
    case 6:
      options.white_balance = 0.2;
      break;
    case 7:
      options.noise_sigma = 4;
      break;
    case 8:
      options.shot_noise = 1;
      break;
    case 9:
      options.gamma_jitter = 0.3;
      break;
    case 10:
      options.saturation = 0.5;
      break;
    default:
      options = SimulationOptions().imaging;
      break;  // all of them
  }
  INFO("effect " << effect);
  cv::RNG a(11), b(11), c(12);
  const cv::Mat first = ApplyImaging(image, options, a);
  const cv::Mat second = ApplyImaging(image, options, b);
  const cv::Mat other = ApplyImaging(image, options, c);
  CHECK(cv::norm(first, second, cv::NORM_INF) == 0);
  if (effect != 5 && effect != 10) {  // vignetting and a fixed saturation are not random
    CHECK(cv::norm(first, other, cv::NORM_INF) > 0);
  }
  // Amounts are drawn in [0, max]: over a few seeds the effect shows clearly.
  double largest = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    cv::RNG rng(seed);
    largest = std::max(
        largest, cv::norm(ApplyImaging(image, options, rng), image, cv::NORM_L1) / image.total());
  }
  CHECK(largest > 1.0);
  CHECK(EncodeJpeg(first, 80) == EncodeJpeg(second, 80));
}

TEST_CASE("Scene change: regions live on the ground, the season shifts colours", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm));
  const LocalEnu area(map.PixelToWgs84({300, 300}));
  ChangeOptions options;
  options.regions_per_km2 = 500;
  const SceneChange change(map, area, options, 4), same(map, area, options, 4);
  const std::vector<ChangeRegion> small = change.RegionsIn({0, 0}, {50, 50});
  const std::vector<ChangeRegion> large = same.RegionsIn({-150, -150}, {150, 150});
  REQUIRE_FALSE(small.empty());
  CHECK(large.size() > small.size());
  for (const ChangeRegion& region : small) {
    bool found = false;
    for (const ChangeRegion& other : large) {
      found = found || (other.outline == region.outline && other.recolour == region.recolour);
    }
    CHECK(found);
  }
  // Painting changes the map patch; a different seed paints elsewhere.
  const cv::Rect window(100, 100, 400, 400);
  cv::Mat patch = map.Read(window).image, other_seed = patch.clone();
  const cv::Mat original = patch.clone();
  change.ApplyToPatch(window, &patch);
  SceneChange(map, area, options, 5).ApplyToPatch(window, &other_seed);
  CHECK(cv::norm(patch, original, cv::NORM_L1) > 0);
  CHECK(cv::norm(patch, other_seed, cv::NORM_L1) > 0);
  // The same region drawn on a half-resolution read lands on the same ground.
  cv::Mat half = map.Read(window, {200, 200}).image;
  const cv::Mat half_original = half.clone();
  change.ApplyToPatch(window, &half);
  const auto changed = [](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat difference, gray;
    cv::absdiff(a, b, difference);
    cv::cvtColor(difference, gray, cv::COLOR_BGR2GRAY);
    return cv::Mat(gray > 0);
  };
  cv::Mat changed_half;
  cv::resize(changed(patch, original), changed_half, {200, 200}, 0, 0, cv::INTER_AREA);
  const cv::Mat half_diff = changed(half, half_original);
  const double overlap = cv::countNonZero(changed_half & half_diff);
  CHECK(overlap > 0.5 * cv::countNonZero(half_diff));

  // Season: green vegetation turns towards yellow; the shift is off at 0.
  ChangeOptions season;
  season.season_shift = 1;
  cv::Mat green(4, 4, CV_8UC3, cv::Scalar(40, 140, 50));
  SceneChange(map, area, season, 1).ApplySeason(&green);
  const cv::Vec3b shifted = green.at<cv::Vec3b>(0, 0);
  CHECK(shifted[2] - shifted[1] > 50 - 140 + 40);  // red gained on green
  season.season_shift = 0;
  cv::Mat unchanged(4, 4, CV_8UC3, cv::Scalar(40, 140, 50));
  SceneChange(map, area, season, 1).ApplySeason(&unchanged);
  CHECK(unchanged.at<cv::Vec3b>(0, 0) == cv::Vec3b(40, 140, 50));
}

TEST_CASE("Frame renderer: a pose off the map is rejected", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm));
  FrameRenderer renderer(map, test::SmallCleanOptions().camera.ToCamera());
  CameraPose pose;
  pose.position = map.PixelToWgs84({300, 300});
  pose.height_m = 40;
  cv::Mat image;
  RenderStats stats;
  REQUIRE(renderer.Render(pose, nullptr, &image, &stats) == RenderStatus::kOk);
  CHECK(image.size() == cv::Size(160, 120));
  CHECK(stats.fit_residual_px < 0.01);
  CHECK(stats.read_size == stats.window.size());  // frames finer than the map: full resolution
  pose.position = map.PixelToWgs84({10, 300});
  CHECK(renderer.Render(pose, nullptr, &image) == RenderStatus::kOffMap);
  CHECK(image.empty());
  // High above: the frame is coarser than the map, which is read at a reduced size.
  pose.position = map.PixelToWgs84({300, 300});
  pose.height_m = 150;
  REQUIRE(renderer.Render(pose, nullptr, &image, &stats) == RenderStatus::kOk);
  CHECK(stats.read_size.width < stats.window.width);

  // Over a hole: rejected after reading the map the first time, from memory the second time.
  const GeoMap holes =
      GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm, /*holes=*/true, "holes.tif"));
  FrameRenderer over_holes(holes, test::SmallCleanOptions().camera.ToCamera());
  pose.position = holes.PixelToWgs84({210, 245});
  pose.height_m = 40;
  CHECK(over_holes.Render(pose, nullptr, &image, &stats) == RenderStatus::kHole);
  CHECK_FALSE(stats.window.empty());
  pose.yaw_deg = 30;
  CHECK(over_holes.Render(pose, nullptr, &image, &stats) == RenderStatus::kHole);
  CHECK(stats.window.empty());
  CHECK(image.empty());
}

TEST_CASE("Map degradation: coarser GeoTIFF in the source CRS, holes kept", "[simulation]") {
  test::TempDir dir;
  // The brighton orthophoto (UTM 15N, 0.5 m/px) at 1 m/px, blurred and graded, via Simulate().
  const GeoMap brighton = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.altitude_min_m = 20;
  options.flight.altitude_max_m = 25;
  options.flight.frames = 1;
  options.map_degradation.resolution_m = 1.0;
  options.map_degradation.blur_sigma_px = 0.8;
  options.map_degradation.contrast = 1.2;
  options.map_degradation.saturation = 0.7;
  Simulate(brighton, options, dir.File("out"));
  const GeoMap degraded = GeoMap::Open(dir.File("out/map.tif"));
  CHECK(degraded.crs().Authority() == "EPSG:32615");
  CHECK(degraded.meters_per_pixel() == Approx(1.0).epsilon(0.02));
  CHECK(degraded.width() == 106);
  for (const cv::Point2d& corner : {cv::Point2d(-0.5, -0.5), cv::Point2d(1, 1)}) {
    const cv::Point2d source(-0.5 + (corner.x + 0.5) * 212.0 / 106, -0.5 + (corner.y + 0.5) * 2);
    CHECK(GeodesicDistance(degraded.PixelToWgs84(corner), brighton.PixelToWgs84(source)) < 1e-3);
  }
  const cv::Mat source = brighton.Read({0, 0, 212, 212}, {106, 106}).image;
  CHECK(cv::norm(degraded.Read({0, 0, 106, 106}).image, source, cv::NORM_L1) / source.total() > 5);

  // A geographic map with holes at 2 m/px.
  const GeoMap holes =
      GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kGeographic, /*holes=*/true));
  MapDegradationOptions coarse;
  coarse.resolution_m = 2.0;
  WriteDegradedMap(holes, coarse, dir.File("coarse.tif"));
  const GeoMap reread = GeoMap::Open(dir.File("coarse.tif"));
  CHECK(reread.crs().IsGeographic());
  CHECK(reread.meters_per_pixel() == Approx(2.0).epsilon(0.02));
  const MapPatch patch = reread.Read({0, 0, reread.width(), reread.height()});
  const cv::Point2d in_hole = reread.Wgs84ToPixel(holes.PixelToWgs84({210, 245}));
  const cv::Point2d on_data = reread.Wgs84ToPixel(holes.PixelToWgs84({300, 150}));
  CHECK(patch.mask.at<uchar>(cv::Point(in_hole)) == 0);
  CHECK(patch.mask.at<uchar>(cv::Point(on_data)) == 255);

  MapDegradationOptions finer;
  finer.resolution_m = 0.1;
  GLVL_CHECK_THROWS(DegradeMap(holes, finer), std::invalid_argument, "is finer than the map");
}

}  // namespace
}  // namespace glvl
