#include "libglvl/localization/localizer.h"

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/georef/geodesy.h"
#include "libglvl/georef/raster_writer.h"
#include "libglvl/localization/integrity.h"
#include "libglvl/localization/presets.h"
#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// A 1200 x 900 px synthetic map at 0.5 m/px and a localizer on it.
struct Scene {
  test::TempDir dir;
  GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {900, 760}, 0.5, 21);
  static Config SceneConfig() {
    Config config =
        ResolveConfig(Config::Parse("preset: sift\n"
                                    "index: {tiling: {size: 150, stride: 75}}\n"
                                    "detector: {max_features: 1500}\n"));
    return config;
  }
  Localizer localizer{(RegisterBuiltinPlugins(), map), SceneConfig()};

  // A nadir view of 640 x 480 px at 0.2 m/px (Frame(0.2)) centred on map pixel (450.25, 380.75),
  // turned 30 degrees.
  cv::Mat View() const {
    return RenderView(map, NadirMapFromFrame({640, 480}, {450.25, 380.75}, 0.2 / 0.5, 30),
                      {640, 480});
  }

  // A nadir camera whose frame pixel covers `mpp` metres, 640 x 480, at 100 m.
  static FrameInput Frame(double mpp) {
    FrameInput frame;
    Camera camera;
    camera.width = 640;
    camera.height = 480;
    camera.fx = camera.fy = 100.0 / mpp;
    camera.cx = 319.5;
    camera.cy = 239.5;
    frame.camera = camera;
    frame.meta.rel_alt_m = 100.0;
    return frame;
  }
};

TEST_CASE("Localizer: a synthetic perspective view is localized within half a map pixel",
          "[localization]") {
  Scene scene;
  const double heading = GENERATE(0.0, 35.0, -120.0);
  const double frame_mpp = 0.2;  // frames finer than the map, as from a drone
  const cv::Point2d centre(510.25, 420.75);
  const cv::Matx33d map_from_frame =
      NadirMapFromFrame({640, 480}, centre, frame_mpp / 0.5, heading, 2e-5);
  const cv::Mat frame = RenderView(scene.map, map_from_frame, {640, 480});
  const Fix fix = scene.localizer.Localize(frame, Scene::Frame(frame_mpp));
  REQUIRE(fix.success);
  const cv::Point2d found = scene.map.Wgs84ToPixel({fix.lat, fix.lon});
  CHECK(cv::norm(found - centre) < 0.5);
  // The fix's heading is from true north; UTM's grid north here (300 km E in zone 35) is turned
  // by the meridian convergence, about -3.2 degrees.
  const LatLon at = scene.map.PixelToWgs84(centre);
  const double grid_north =
      GeodesicAzimuth(at, scene.map.PixelToWgs84(centre + cv::Point2d(0, -100)));
  CHECK(std::abs(std::remainder(grid_north, 360.0) + 3.2) < 0.2);
  CHECK(std::abs(std::remainder(fix.heading_deg - (heading + grid_north), 360.0)) < 0.5);
  CHECK(fix.inliers >= 50);
  // The fit's own uncertainty is small; the map's default accuracy, 4 pixels of 0.5 m, dominates.
  CHECK(fix.sigma_m >= 2.0);
  CHECK(fix.sigma_m < 2.1);
  CHECK(fix.pl_m == Approx(ProtectionLevel(fix.sigma_m, 1e-3)));
  CHECK(fix.confidence > 0.9);
  CHECK_FALSE(fix.rejected);
  CHECK(fix.frame_mpp == Approx(frame_mpp).epsilon(0.05));
  CHECK(fix.reason.empty());
  CHECK(fix.time_s > 0);
}

TEST_CASE("Localizer: a fix carries its evidence; a map that repeats itself gives a runner-up",
          "[localization]") {
  Scene scene;
  const cv::Mat frame = scene.View();
  const Fix fix = scene.localizer.Localize(frame, Scene::Frame(0.2));
  REQUIRE(fix.success);
  const FixEvidence& evidence = fix.evidence;
  CHECK(evidence.log10_nfa < -50);
  CHECK(evidence.inlier_ratio == Approx(static_cast<double>(fix.inliers) / fix.matches));
  CHECK(evidence.inlier_spread > 0.3);  // inliers all over the frame
  CHECK(evidence.inlier_spread <= 1.0);
  CHECK(evidence.anisotropy >= 1.0);
  CHECK(evidence.anisotropy < 1.05);
  CHECK(evidence.scale_ratio == Approx(1.0).epsilon(0.05));
  CHECK(evidence.runner_up_inliers == 0);
  CHECK(evidence.screen_inliers == 0);  // no screening in this preset

  // The same texture twice side by side, 450 m apart: the frame fits both copies equally well.
  const cv::Size size(scene.map.width(), scene.map.height());
  const MapPatch whole = scene.map.Read({{0, 0}, size}, size);
  cv::Mat twice;
  cv::hconcat(whole.image, whole.image, twice);
  WriteGeoTiff(scene.dir.File("twice.tif"), twice, scene.map.geo_transform(), "EPSG:32635");
  Config config = Scene::SceneConfig();
  config.Merge(Config::Parse("localizer: {top_k: 20, early_exit_inliers: 0}\n"));
  const Localizer on_twice(GeoMap::Open(scene.dir.File("twice.tif")), config);
  const Fix ambiguous = on_twice.Localize(frame, Scene::Frame(0.2));
  REQUIRE(ambiguous.success);
  CHECK(ambiguous.evidence.runner_up_inliers >= 0.8 * ambiguous.inliers);
  // Without altitude and camera the scale is unknown.
  FrameInput unknown = Scene::Frame(0.2);
  unknown.meta.rel_alt_m.reset();
  const Fix unscaled = scene.localizer.Localize(frame, unknown);
  REQUIRE(unscaled.success);
  CHECK(unscaled.evidence.scale_ratio == 0);
}

TEST_CASE("Localizer: sigma_m adds the map's accuracy; a fit below min_confidence is not reported",
          "[localization]") {
  Scene scene;
  const cv::Mat frame = scene.View();
  const auto localize = [&](const std::string& yaml) {
    Config config = Scene::SceneConfig();
    config.Merge(Config::Parse(yaml));
    return Localizer(scene.map, config).Localize(frame, Scene::Frame(0.2));
  };
  const Fix exact = localize("map: {accuracy_m: 0}\n");
  REQUIRE(exact.success);
  CHECK(exact.sigma_m < 0.3);  // the fit alone: a fraction of the 0.5 m pixel
  const Fix coarse = localize("map: {accuracy_m: 3}\n");
  REQUIRE(coarse.success);
  CHECK(coarse.sigma_m == Approx(std::hypot(exact.sigma_m, 3.0)));
  CHECK(coarse.pl_m == Approx(ProtectionLevel(coarse.sigma_m, 1e-3)));
  CHECK(coarse.confidence == exact.confidence);
  // The same fit, held to a confidence it cannot reach: no fix, and the reason says why.
  const Fix strict = localize("integrity: {min_confidence: 0.999999}\n");
  CHECK_FALSE(strict.success);
  CHECK(strict.rejected);
  CHECK(strict.confidence == Approx(exact.confidence));
  CHECK(strict.reason.rfind("not trusted: confidence ", 0) == 0);
  CHECK(strict.reason.find("< 1.00 (integrity.min_confidence): ") != std::string::npos);
  CHECK(strict.reason.find(std::to_string(exact.inliers) + " inliers of ") != std::string::npos);
  // An unmatched frame is not "rejected": there was no fit to weigh.
  const Fix blank = scene.localizer.Localize(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)),
                                             Scene::Frame(0.2));
  CHECK_FALSE(blank.success);
  CHECK_FALSE(blank.rejected);
}

TEST_CASE("Localizer: Describe() is the query Retrieve() ranks the patches by", "[localization]") {
  Scene scene;
  const cv::Mat frame = scene.View();
  const cv::Mat query = scene.localizer.Describe(frame, Scene::Frame(0.2));
  REQUIRE_FALSE(query.empty());
  CHECK(query.cols == scene.localizer.index().descriptors().dims());
  const std::vector<Candidate> ranked = scene.localizer.index().TopK(query, 0);
  const std::vector<Candidate> retrieved = scene.localizer.Retrieve(frame, Scene::Frame(0.2), 0);
  REQUIRE(ranked.size() == retrieved.size());
  REQUIRE(ranked.size() > 1);
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    CHECK(ranked[i].patch == retrieved[i].patch);
    CHECK(ranked[i].score == retrieved[i].score);
  }
  // A frame Retrieve() ranks nothing for (an empty image) has no query.
  CHECK(scene.localizer.Describe(cv::Mat(), Scene::Frame(0.2)).empty());
  CHECK(scene.localizer.Retrieve(cv::Mat(), Scene::Frame(0.2), 0).empty());
}

TEST_CASE("Localizer: a position prior limits the search; a fit outside it is rejected",
          "[localization]") {
  Scene scene;
  const cv::Mat frame = scene.View();
  const LatLon truth = scene.map.PixelToWgs84({450.25, 380.75});
  const auto with_prior = [&](const LatLon& prior, double radius_m) {
    FrameInput input = Scene::Frame(0.2);
    input.meta.prior_lat = prior.lat;
    input.meta.prior_lon = prior.lon;
    input.meta.prior_radius_m = radius_m;
    return input;
  };
  const Fix cold = scene.localizer.Localize(frame, Scene::Frame(0.2));
  REQUIRE(cold.success);
  // Near the truth: the same fix, from fewer candidates at most.
  const Fix near =
      scene.localizer.Localize(frame, with_prior(GeodesicDestination(truth, 45, 20), 50));
  REQUIRE(near.success);
  CHECK(near.lat == cold.lat);
  CHECK(near.lon == cold.lon);
  CHECK(near.candidates_tried <= cold.candidates_tried);
  // Ranking with a prior scores the patches it allows alone: every one for a wide circle, those
  // near the truth for a narrow one (the patches far from it skipped before any geodesic).
  const std::size_t all = scene.localizer.Retrieve(frame, Scene::Frame(0.2), 0).size();
  CHECK(scene.localizer.Retrieve(frame, with_prior(truth, 1e6), 0).size() == all);
  const std::size_t narrow = scene.localizer.Retrieve(frame, with_prior(truth, 1), 0).size();
  CHECK(narrow >= 1);
  CHECK(narrow < all);
  // The prior's circle misses the map: no candidate at all.
  const Fix far =
      scene.localizer.Localize(frame, with_prior(GeodesicDestination(truth, 0, 5000), 100));
  CHECK_FALSE(far.success);
  CHECK(far.reason.find("reaches no patch of the map") != std::string::npos);
  CHECK(far.reason.find("(radius 100 m)") != std::string::npos);
  // Patches reach into the circle, but the fit puts the frame 60 m from a prior of radius 40 m.
  const Fix outside =
      scene.localizer.Localize(frame, with_prior(GeodesicDestination(truth, 90, 60), 40));
  CHECK_FALSE(outside.success);
  CHECK(outside.reason == "the fit puts the frame 60 m from its prior, outside its radius 40 m");
  // A prior that is not one (no radius, a latitude past the pole): this frame's no fix, no throw.
  FrameInput half = Scene::Frame(0.2);
  half.meta.prior_lat = truth.lat;
  half.meta.prior_lon = truth.lon;
  const Fix no_radius = scene.localizer.Localize(frame, half);
  CHECK_FALSE(no_radius.success);
  CHECK(no_radius.reason.find("needs prior_lat, prior_lon and prior_radius_m") !=
        std::string::npos);
  const Fix polar = scene.localizer.Localize(frame, with_prior({95, truth.lon}, 40));
  CHECK_FALSE(polar.success);
  CHECK(polar.reason.find("|lat| <= 90") != std::string::npos);
}

TEST_CASE("Localizer: frame_blur_px smooths the scaled frame before detection", "[localization]") {
  Scene scene;
  const cv::Point2d centre(510.25, 420.75);
  const cv::Matx33d map_from_frame = NadirMapFromFrame({640, 480}, centre, 0.2 / 0.5, 20.0);
  const cv::Mat frame = RenderView(scene.map, map_from_frame, {640, 480});
  Config config = Scene::SceneConfig();
  config.Block("localizer").Set("frame_blur_px", 1.5);
  const Localizer blurred(scene.map, config);
  CHECK(blurred.options().frame_blur_px == 1.5);
  const Fix sharp_fix = scene.localizer.Localize(frame, Scene::Frame(0.2));
  const Fix blurred_fix = blurred.Localize(frame, Scene::Frame(0.2));
  REQUIRE(sharp_fix.success);
  REQUIRE(blurred_fix.success);
  // Other keypoints on the smoothed frame, the same place.
  CHECK(blurred_fix.matches != sharp_fix.matches);
  CHECK(cv::norm(scene.map.Wgs84ToPixel({blurred_fix.lat, blurred_fix.lon}) - centre) < 0.5);
}

TEST_CASE("Localizer: frames are turned north up for a detector that is not rotation invariant",
          "[localization]") {
  // XFeat (plugins/dnn) is learned upright. The frame below is turned 120 degrees.
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {600, 500}, 0.5, 21);
  RegisterBuiltinPlugins();
  const auto localizer_with = [&](const std::string& localizer_yaml) {
    return std::make_unique<Localizer>(
        map,
        ResolveConfig(Config::Parse("preset: dnn-xfeat\n"
                                    "index: {tiling: {size: 150, stride: 75}}\n"
                                    "localizer: " +
                                    localizer_yaml + "\n")),
        dir.File("index.idx"));
  };
  const double heading = -120;
  const cv::Point2d centre(310.25, 260.75);
  const cv::Matx33d map_from_frame = NadirMapFromFrame({640, 480}, centre, 0.2 / 0.5, heading);
  const cv::Mat frame = RenderView(map, map_from_frame, {640, 480});
  const std::unique_ptr<Localizer> search = localizer_with("{rotation_step_deg: 45}");
  const std::unique_ptr<Localizer> no_search = localizer_with("{rotation_step_deg: 0}");
  FrameInput input = Scene::Frame(0.2);
  SECTION("without a heading the rotation search finds it") {
    const Fix fix = search->Localize(frame, input);
    CAPTURE(fix.reason);
    REQUIRE(fix.success);
    CHECK(cv::norm(map.Wgs84ToPixel({fix.lat, fix.lon}) - centre) < 1.0);
  }
  SECTION("with the heading it is found at the first try") {
    input.meta.yaw_deg = heading + 360;
    const Fix fix = no_search->Localize(frame, input);
    CAPTURE(fix.reason);
    REQUIRE(fix.success);
    CHECK(cv::norm(map.Wgs84ToPixel({fix.lat, fix.lon}) - centre) < 1.0);
  }
  SECTION("a heading 180 degrees off is recovered by the search") {
    input.meta.yaw_deg = heading + 180;
    CHECK(search->Localize(frame, input).success);
    CHECK_FALSE(no_search->Localize(frame, input).success);
  }
  SECTION("without a heading or a search the turned frame is not found") {
    CHECK_FALSE(no_search->Localize(frame, input).success);
  }
  SECTION("a local search (the tracker's) tries the heading it is given only") {
    input.local_search = true;
    const LatLon near = map.PixelToWgs84(centre + cv::Point2d(10, 0));
    input.meta.prior_lat = near.lat;
    input.meta.prior_lon = near.lon;
    input.meta.prior_radius_m = 30;
    input.meta.yaw_deg = heading + 360;
    const Fix fix = search->Localize(frame, input);
    CAPTURE(fix.reason);
    REQUIRE(fix.success);
    CHECK(cv::norm(map.Wgs84ToPixel({fix.lat, fix.lon}) - centre) < 1.0);
    input.meta.yaw_deg = heading + 180;  // the reverse is not a fallback here
    CHECK_FALSE(search->Localize(frame, input).success);
  }
}

TEST_CASE("Localizer: screening ranks every turn's candidates, the matcher sees the best",
          "[localization]") {
  // XFeat with LightGlue behind a mutual-nearest-neighbour screen; the frame is turned -112.5
  // degrees, half-way between two 45-degree turns of the rotation search.
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {600, 500}, 0.5, 21);
  RegisterBuiltinPlugins();
  const auto localizer_with = [&](const std::string& yaml) {
    return std::make_unique<Localizer>(
        map,
        ResolveConfig(Config::Parse("preset: dnn-xfeat\n"
                                    "matcher: {name: lightglue, max_keypoints: 512}\n"
                                    "index: {tiling: {size: 150, stride: 75}}\n"
                                    "localizer: {early_exit_inliers: 0}\n" +
                                    yaml)),
        dir.File("index.idx"));
  };
  const double heading = -112.5;
  const cv::Point2d centre(310.25, 260.75);
  const cv::Matx33d map_from_frame = NadirMapFromFrame({640, 480}, centre, 0.2 / 0.5, heading);
  const cv::Mat frame = RenderView(map, map_from_frame, {640, 480});
  FrameInput input = Scene::Frame(0.2);
  const std::unique_ptr<Localizer> screened = localizer_with("screen: {keep: 1}\n");
  const Fix fix = screened->Localize(frame, input);
  CAPTURE(fix.reason);
  REQUIRE(fix.success);
  // Within 1.5 map pixels (0.75 m): the frame is turned 22.5 degrees from the nearest turn the
  // search tries. (It was 0.99 px with the map's descriptors in bytes, 1.02 px in half floats: a
  // bound of 1 px sat on the noise.)
  CHECK(cv::norm(map.Wgs84ToPixel({fix.lat, fix.lon}) - centre) < 1.5);
  // The fix's heading is from true north, the map's grid north (UTM zone 35) is turned from it.
  const double grid_north = GeodesicAzimuth(map.PixelToWgs84(centre),
                                            map.PixelToWgs84(centre + cv::Point2d(0, -100)));
  CHECK(std::abs(std::remainder(fix.heading_deg - grid_north - heading, 360.0)) < 1.0);
  // Eight turns of top_k = 5 candidates screened (fewer where a patch is missing), one matched.
  CHECK(fix.candidates_tried > 8);
  // Put upright by the screen's homography, the frame gives more LightGlue inliers than at the
  // nearest turn of the search.
  const Fix at_turn =
      localizer_with("screen: {keep: 1, refine_turn_deg: 0}\n")->Localize(frame, input);
  REQUIRE(at_turn.success);
  CHECK(fix.inliers > at_turn.inliers);
  // With a heading only its turn is screened (its reverse only when that fails).
  input.meta.yaw_deg = heading + 360 + 3;
  const Fix with_heading = screened->Localize(frame, input);
  REQUIRE(with_heading.success);
  CHECK(with_heading.candidates_tried < fix.candidates_tried);
  CHECK(cv::norm(map.Wgs84ToPixel({with_heading.lat, with_heading.lon}) - centre) < 1.0);

  CHECK_THROWS_WITH(localizer_with("screen: {keep: -1}\n"),
                    Catch::Contains("screen_keep = -1, must be >= 0"));
  CHECK_THROWS_WITH(localizer_with("screen: {keep: 1, matcher: {name: bruteforce, ratoi: 1}}\n"),
                    Catch::Contains("screen.matcher: unknown key 'ratoi'"));
  CHECK_THROWS_WITH(localizer_with("screen: {kep: 1}\n"), Catch::Contains("unknown key 'kep'"));
}

TEST_CASE("Localizer: a homography that stretches the frame is rejected with the reason",
          "[localization]") {
  // The frame stretched 1.4 times along x against y is no view of flat ground from a camera
  // near nadir (1.4 = 1 / cos 44 degrees of tilt); the unstretched view is found.
  Scene scene;
  const cv::Point2d centre(450, 380);
  const cv::Matx33d nadir = NadirMapFromFrame({640, 480}, centre, 0.25 / 0.5, 20);
  const cv::Matx33d stretch(1.4, 0, 319.5 * (1 - 1.4), 0, 1, 0, 0, 0, 1);
  const cv::Mat frame = RenderView(scene.map, nadir * stretch, {640, 480});
  const FrameInput input = Scene::Frame(0.25);
  const Fix fix = scene.localizer.Localize(frame, input);
  CHECK_FALSE(fix.success);
  CHECK_THAT(fix.reason, Catch::Contains("stretches the frame") &&
                             Catch::Contains("more than max_anisotropy 1.2"));
  Config config = Scene::SceneConfig();
  config.Merge(Config::Parse("localizer: {max_anisotropy: 0}\n"));
  const Localizer unchecked(scene.map, config);
  CHECK(unchecked.Localize(frame, input).success);
  CHECK(scene.localizer.Localize(RenderView(scene.map, nadir, {640, 480}), input).success);
  Config bad = Scene::SceneConfig();
  bad.Merge(Config::Parse("localizer: {max_anisotropy: 0.5}\n"));
  CHECK_THROWS_WITH(Localizer(scene.map, bad), Catch::Contains("max_anisotropy = 0.5"));
}

TEST_CASE("Localizer: an index made with another model file is rebuilt", "[localization]") {
  // The config names the model; the index also depends on the model's bytes.
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {300, 300}, 0.5, 4);
  RegisterBuiltinPlugins();
  for (const char* file : {"xfeat.yaml", "xfeat.onnx"}) {
    std::filesystem::copy_file(test::SourcePath(std::string("plugins/dnn/models/") + file),
                               dir.File(file));
  }
  const auto localizer = [&] {
    return Localizer(map,
                     ResolveConfig(Config::Parse("preset: dnn-xfeat\n"
                                                 "detector: {name: dnn, model: " +
                                                 dir.File("xfeat.yaml") + "}\n")),
                     dir.File("index.idx"));
  };
  CHECK_FALSE(localizer().index_loaded());
  CHECK(localizer().index_loaded());
  std::ofstream(dir.File("xfeat.yaml"), std::ios::app) << "# retrained\n";
  CHECK_FALSE(localizer().index_loaded());
}

TEST_CASE("Localizer: without altitude, a scale search finds the frame", "[localization]") {
  Scene scene;
  const cv::Point2d centre(300, 600);
  const cv::Matx33d map_from_frame = NadirMapFromFrame({640, 480}, centre, 0.3 / 0.5, 70);
  const cv::Mat frame = RenderView(scene.map, map_from_frame, {640, 480});
  FrameInput input;  // no camera, no metadata
  const Fix fix = scene.localizer.Localize(frame, input);
  REQUIRE(fix.success);
  CHECK(cv::norm(scene.map.Wgs84ToPixel({fix.lat, fix.lon}) - centre) < 0.5);
}

TEST_CASE("Localizer: blank, empty and unrelated frames give no fix with a reason",
          "[localization]") {
  Scene scene;
  const FrameInput input = Scene::Frame(0.2);
  const Fix blank =
      scene.localizer.Localize(cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), input);
  CHECK_FALSE(blank.success);
  CHECK(blank.reason == "blank frame: no texture to match");
  const Fix empty = scene.localizer.Localize(cv::Mat(), input);
  CHECK_FALSE(empty.success);
  CHECK(empty.reason == "empty image");
  // A frame from somewhere else: noise the map does not contain.
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG(5).fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, {5, 5}, 1.5);
  const Fix elsewhere = scene.localizer.Localize(noise, input);
  CHECK_FALSE(elsewhere.success);
  CHECK_FALSE(elsewhere.reason.empty());
  const Fix wrong_type = scene.localizer.Localize(cv::Mat(10, 10, CV_32F, 1.0f), input);
  CHECK_FALSE(wrong_type.success);
  CHECK(wrong_type.reason == "expected an 8-bit gray or BGR image");
  // A camera of another aspect ratio is a per-frame failure, not an exception.
  FrameInput odd = input;
  odd.camera->height = 640;
  odd.camera->cy = 319.5;
  const Fix aspect = scene.localizer.Localize(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)) + 1, odd);
  CHECK_FALSE(aspect.success);
}

TEST_CASE("Localizer: bad configs name the key and list what is accepted", "[localization]") {
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {400, 300}, 0.5, 2);
  RegisterBuiltinPlugins();
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("detector: {name: surf}\n", "run.yaml"))),
      std::invalid_argument, "unknown detector 'surf'; registered: dnn, orb, sift");
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("localizer: {top_kk: 3}\n", "run.yaml"))),
      std::invalid_argument, "localizer: unknown key 'top_kk'; known keys:");
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("extra_block: {a: 1}\n", "run.yaml"))),
      std::invalid_argument, "unknown key 'extra_block'");
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("localizer: {top_k: -1}\n", "run.yaml"))),
      std::invalid_argument, "LocalizerOptions.top_k = -1");
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("localizer: {frame_blur_px: -1}\n", "run.yaml"))),
      std::invalid_argument, "LocalizerOptions.frame_blur_px = -1, must be in [0, 10]");
  GLVL_CHECK_THROWS(
      Localizer(map, ResolveConfig(Config::Parse("matcher: {ratio: 2}\n", "run.yaml"))),
      std::invalid_argument, "ratio");
}

TEST_CASE("Localizer: the resolved config has every default and rebuilds the same localizer",
          "[localization]") {
  Scene scene;
  const Config& resolved = scene.localizer.config();
  const std::string yaml = resolved.ToYaml();
  for (const char* key : {"top_k:", "early_exit_inliers:", "threshold_px:", "loss:", "words:",
                          "upsample:", "preset: sift"}) {
    CHECK(yaml.find(key) != std::string::npos);
  }
  const Config given = Config::Parse(yaml, "config.yaml");
  Localizer again(scene.map, given);
  CHECK(again.config().ToYaml() == yaml);
  // The localizer resolves a copy: the caller's tree is as it was given.
  const Config preset = Preset("sift");
  const std::string before = preset.ToYaml();
  Localizer from_preset(scene.map, preset);
  CHECK(preset.ToYaml() == before);
  CHECK(from_preset.config().ToYaml() != before);
}

TEST_CASE("Localizer: a frame with few pixels at the main index level is matched at the fine one",
          "[localization]") {
  // A 0.5 m/px map indexed at its own resolution; a low frame (0.08 m/px, 51 m x 38 m) has
  // 102 x 77 px there, too few for XFeat (no scale space), and 205 x 154 px at the fine level
  // (0.25 m/px).
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {400, 400}, 0.5, 9);
  RegisterBuiltinPlugins();
  const auto localizer_with = [&](const std::string& index_yaml) {
    return std::make_unique<Localizer>(
        map,
        ResolveConfig(Config::Parse("preset: dnn-xfeat\nindex: {tiling: {size: 100, stride: 50}, " +
                                    index_yaml + "}\n")),
        dir.File("index.idx"));
  };
  const cv::Point2d centre(210.25, 190.75);
  const double frame_mpp = 0.08;
  const cv::Mat frame =
      RenderView(map, NadirMapFromFrame({640, 480}, centre, frame_mpp / 0.5, 30), {640, 480});
  const FrameInput input = Scene::Frame(frame_mpp);
  const std::unique_ptr<Localizer> coarse = localizer_with("upsample: 1");
  CHECK(coarse->fine_index() == nullptr);
  const Fix at_main = coarse->Localize(frame, input);
  const std::unique_ptr<Localizer> two = localizer_with("upsample: 1, fine_upsample: 2");
  REQUIRE(two->fine_index() != nullptr);
  CHECK(two->index().resolution_m() == Approx(0.5).epsilon(1e-3));
  CHECK(two->fine_index()->resolution_m() == Approx(0.25).epsilon(1e-3));
  CHECK(std::filesystem::exists(dir.File("index-fine.idx")));
  const Fix fine = two->Localize(frame, input);
  REQUIRE(fine.success);
  CHECK(cv::norm(map.Wgs84ToPixel({fine.lat, fine.lon}) - centre) < 0.5);
  CHECK(fine.inliers > 2 * at_main.inliers);
  // Both levels are loaded from their files the next time.
  CHECK(localizer_with("upsample: 1, fine_upsample: 2")->index_loaded());
  CHECK_THROWS_WITH(localizer_with("upsample: 2, fine_upsample: 2"),
                    Catch::Contains("fine_upsample = 2, must be 0 (none) or > upsample (2)"));
}

TEST_CASE("Localizer: an index file is built once, then loaded", "[localization]") {
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {600, 400}, 0.5, 4);
  RegisterBuiltinPlugins();
  const std::string index = dir.File("map.glvlindex");
  const Config config =
      ResolveConfig(Config::Parse("index: {upsample: 1, min_resolution_m: 0.5}\n"));
  Localizer first(map, config, index);
  CHECK_FALSE(first.index_loaded());
  CHECK(first.index_rebuild_reason().empty());  // there was no file: nothing to explain
  Localizer second(map, config, index);
  CHECK(second.index_loaded());
  CHECK(second.index_rebuild_reason().empty());
  // Another configuration rebuilds it, and says why.
  Localizer third(map, ResolveConfig(Config::Parse("index: {upsample: 1, min_resolution_m: 1}\n")),
                  index);
  CHECK_FALSE(third.index_loaded());
  CHECK(third.index_rebuild_reason().find("was built for another map or configuration") !=
        std::string::npos);
  CHECK(third.index_rebuild_reason().find("--rebuild-index") == std::string::npos);
  // A damaged file too.
  std::ofstream(index, std::ios::trunc) << "not an index";
  Localizer fourth(map, config, index);
  CHECK_FALSE(fourth.index_loaded());
  CHECK(fourth.index_rebuild_reason().find("map.glvlindex' is truncated or corrupt") !=
        std::string::npos);
}

}  // namespace
}  // namespace glvl
