#include "libglvl/simulation/simulation_options.h"

#include <stdexcept>

#include "libglvl/simulation/flight_path.h"
#include "libglvl/simulation/simulator.h"
#include "tests/simulation/simulation_test_util.h"

namespace glvl {
namespace {

std::string Error(const SimulationOptions& options) {
  std::string error;
  CHECK_FALSE(options.IsValid(&error));
  return error;
}

TEST_CASE("Simulation options: defaults are valid and bad values name the field", "[simulation]") {
  SimulationOptions options;
  std::string error;
  CHECK(options.IsValid(&error));
  CHECK(options.camera.width == 1024);
  CHECK(options.camera.ToCamera().fx == Approx(512 / std::tan(35 * CV_PI / 180)));

  SimulationOptions bad = options;
  bad.flight.altitude_min_m = -5;
  CHECK(Error(bad) == "FlightOptions.altitude_min_m = -5, must be > 0");
  bad = options;
  bad.flight.altitude_max_m = 50;
  CHECK(Error(bad) == "FlightOptions.altitude_max_m = 50, must be >= altitude_min_m (100)");
  bad = options;
  bad.camera.hfov_deg = 180;
  CHECK(Error(bad) == "CameraOptions.hfov_deg = 180, must be in (0, 180) degrees");
  bad = options;
  bad.flight.path = PathKind::kWaypoints;
  CHECK_THAT(Error(bad), Catch::Contains("FlightOptions.waypoints = '', must be a CSV file"));
  bad = options;
  bad.imaging.jpeg_quality = 0;
  CHECK(Error(bad) == "ImagingOptions.jpeg_quality = 0, must be in [1, 100]");
  bad = options;
  bad.camera.k1 = -0.9;
  CHECK_THAT(Error(bad), Catch::Contains("folds over inside the 1024 x 768 frame"));
  bad = options;
  bad.flight.area = {60.41, 22.46, 60.40, 22.47};
  CHECK_THAT(Error(bad), Catch::Contains("FlightOptions.area = [60.41, 22.46, 60.4, 22.47]"));
  bad = options;
  bad.map_degradation.contrast = 0;
  CHECK(Error(bad) == "MapDegradationOptions.contrast = 0, must be in (0, 10]");
}

TEST_CASE("Simulation options: config blocks, unknown keys and round trip", "[simulation]") {
  Config config = Config::Parse(
      "seed: 7\n"
      "flight: {frames: 12, altitude_min_m: 60, altitude_max_m: 80, path: random_walk}\n"
      "camera: {width: 640, height: 480, hfov_deg: 60}\n",
      "run.yaml");
  const SimulationOptions options = SimulationOptions::FromConfig(config);
  CHECK(options.seed == 7);
  CHECK(options.flight.frames == 12);
  CHECK(options.flight.path == PathKind::kRandomWalk);
  CHECK(options.camera.width == 640);
  CHECK(options.imaging.jpeg_quality == 90);  // a default, written back
  CHECK(config.Block("imaging").Has("jpeg_quality"));
  // The resolved config reads back to the same options.
  Config again = Config::Parse(config.ToYaml(), "resolved.yaml");
  CHECK(SimulationOptions::FromConfig(again).ToConfig().ToYaml() == options.ToConfig().ToYaml());

  Config typo = Config::Parse("flight: {altitude_max: 80}\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(typo), std::invalid_argument,
                    "run.yaml: flight: unknown key 'altitude_max'; known keys:");
  Config top = Config::Parse("sed: 3\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(top), std::invalid_argument,
                    "run.yaml: unknown key 'sed'");
  Config wrong_type = Config::Parse("camera: {width: wide}\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(wrong_type), std::invalid_argument,
                    "run.yaml: camera.width = 'wide'");
  Config negative = Config::Parse("flight: {altitude_min_m: -5}\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(negative), std::invalid_argument,
                    "run.yaml: flight: FlightOptions.altitude_min_m = -5, must be > 0");
  // Enums are read by name, and a name they do not have lists the ones they do.
  Config spiral = Config::Parse("flight: {path: spiral}\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(spiral), std::invalid_argument,
                    "run.yaml: flight.path = 'spiral', must be one of lawnmower, random_walk, "
                    "waypoints");
  Config north = Config::Parse("flight: {heading: north}\n", "run.yaml");
  GLVL_CHECK_THROWS(SimulationOptions::FromConfig(north), std::invalid_argument,
                    "run.yaml: flight.heading = 'north', must be one of track, fixed, random");
}

TEST_CASE("Simulation options: presets", "[simulation]") {
  CHECK(SimulationPresetNames() == std::vector<std::string>{"clean", "realistic", "hard"});
  Config clean_config = SimulationPreset("clean");
  const SimulationOptions clean = SimulationOptions::FromConfig(clean_config);
  CHECK(clean.imaging.noise_sigma == 0);
  CHECK(clean.flight.max_tilt_deg == 0);
  CHECK(clean.change.regions_per_km2 == 0);
  CHECK(clean.camera.k1 == 0);
  Config hard_config = SimulationPreset("hard");
  const SimulationOptions hard = SimulationOptions::FromConfig(hard_config);
  CHECK(hard.flight.max_tilt_deg == 15);
  CHECK(hard.imaging.exposure_ev > SimulationOptions().imaging.exposure_ev);
  Config realistic_config = SimulationPreset("realistic");
  CHECK(SimulationOptions::FromConfig(realistic_config).ToConfig().ToYaml() ==
        SimulationOptions().ToConfig().ToYaml());
  // A user's file over a preset.
  Config merged = SimulationPreset("hard");
  merged.Merge(Config::Parse("flight: {max_tilt_deg: 3}\n", "user.yaml"));
  CHECK(SimulationOptions::FromConfig(merged).flight.max_tilt_deg == 3);
  GLVL_CHECK_THROWS(SimulationPreset("easy"), std::invalid_argument,
                    "unknown simulation preset 'easy'; known: clean, realistic, hard");
}

TEST_CASE("Simulation options: waypoints CSV", "[simulation]") {
  test::TempDir dir;
  test::WriteText(dir.File("good.csv"), "lat,lon,alt_m\n60.405,22.461,40\n60.406,22.462,\n");
  const std::vector<Waypoint> waypoints = ReadWaypoints(dir.File("good.csv"));
  REQUIRE(waypoints.size() == 2);
  CHECK(waypoints[0].position.lat == 60.405);
  CHECK(waypoints[0].altitude_m == 40.0);
  CHECK_FALSE(waypoints[1].altitude_m.has_value());

  test::WriteText(dir.File("columns.csv"), "x,y\n1,2\n3,4\n");
  GLVL_CHECK_THROWS(ReadWaypoints(dir.File("columns.csv")), std::invalid_argument, "lat");
  test::WriteText(dir.File("number.csv"), "lat,lon\n60.4,east\n60.5,22.4\n");
  GLVL_CHECK_THROWS(ReadWaypoints(dir.File("number.csv")), std::invalid_argument, "number.csv:2");
  test::WriteText(dir.File("range.csv"), "lat,lon\n160.4,22.4\n60.5,22.4\n");
  GLVL_CHECK_THROWS(ReadWaypoints(dir.File("range.csv")), std::invalid_argument,
                    "outside WGS 84 range");
  test::WriteText(dir.File("one.csv"), "lat,lon\n60.4,22.4\n");
  GLVL_CHECK_THROWS(ReadWaypoints(dir.File("one.csv")), std::invalid_argument,
                    "a path needs at least 2");
  test::WriteText(dir.File("altitude.csv"), "lat,lon,alt_m\n60.4,22.4,-3\n60.5,22.4,10\n");
  GLVL_CHECK_THROWS(ReadWaypoints(dir.File("altitude.csv")), std::invalid_argument,
                    "alt_m = -3, must be > 0");
  // The simulator reports a bad waypoints file before rendering anything.
  const std::string map_path = test::WriteSyntheticMap(dir, test::MapCrs::kUtm);
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.path = PathKind::kWaypoints;
  options.flight.waypoints = dir.File("columns.csv");
  GLVL_CHECK_THROWS(FlightSimulator(GeoMap::Open(map_path), options), std::invalid_argument,
                    "columns.csv");
}

TEST_CASE("Flight paths: lawnmower lines and random walk stay in the box", "[simulation]") {
  cv::RNG rng(1);
  const cv::Rect2d box(-100, -50, 200, 100);
  auto lawnmower = MakeLawnmowerPath(box, 10, 30);
  std::vector<PathPoint> points(60);
  for (PathPoint& point : points) REQUIRE(lawnmower->Next(rng, &point));
  // Lines run east-west (the longer side), the first from the north-west corner eastwards.
  CHECK(points[0].east_north.x == Approx(-100));
  CHECK(points[0].east_north.y == Approx(50));
  CHECK(points[1].track_deg == Approx(90));
  double max_north_gap = 0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    CHECK(cv::norm(points[i].east_north - points[i - 1].east_north) <= 10 + 1e-9);
    CHECK(box.x - 1e-9 <= points[i].east_north.x);
    CHECK(points[i].east_north.x <= box.x + box.width + 1e-9);
    max_north_gap = std::max(max_north_gap, points[0].east_north.y - points[i].east_north.y);
  }
  CHECK(max_north_gap > 25);  // reached the second line

  auto walk = MakeRandomWalkPath(box, 15, 20);
  for (int i = 0; i < 300; ++i) {
    PathPoint point;
    REQUIRE(walk->Next(rng, &point));
    if (i % 7 == 3) point = walk->Retry(2, rng);
    walk->Accept(point);
    CHECK(point.east_north.x >= box.x - 1e-9);
    CHECK(point.east_north.x <= box.x + box.width + 1e-9);
    CHECK(point.east_north.y >= box.y - 1e-9);
    CHECK(point.east_north.y <= box.y + box.height + 1e-9);
  }

  auto line = MakePolylinePath({{0, 0}, {0, 25}}, {10.0, 20.0}, 10);
  PathPoint point;
  REQUIRE(line->Next(rng, &point));
  CHECK(*point.altitude_m == Approx(10));
  REQUIRE(line->Next(rng, &point));
  CHECK(point.east_north.y == Approx(10));
  CHECK(*point.altitude_m == Approx(14));
  REQUIRE(line->Next(rng, &point));
  CHECK_FALSE(line->Next(rng, &point));  // 25 m long: points at 0, 10, 20
}

}  // namespace
}  // namespace glvl
