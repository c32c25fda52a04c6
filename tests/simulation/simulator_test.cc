#include "libglvl/simulation/simulator.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "libglvl/util/csv.h"
#include "tests/simulation/simulation_test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;
constexpr double kDegree = 3.14159265358979323846 / 180.0;

struct TruthRow {
  std::string frame;
  LatLon centre;
  CameraPose pose;
  double camera_altitude_m = 0;
};

std::vector<TruthRow> ReadTruth(const std::string& path) {
  const CsvTable table = CsvTable::Read(path);
  std::vector<TruthRow> rows;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    TruthRow row;
    row.frame = table.Text(r, table.Column({"frame"}));
    row.centre = {table.Number(r, table.Column({"lat"})), table.Number(r, table.Column({"lon"}))};
    row.pose.position = {table.Number(r, table.Column({"cam_lat"})),
                         table.Number(r, table.Column({"cam_lon"}))};
    row.pose.height_m = table.Number(r, table.Column({"rel_alt_m"}));
    row.pose.yaw_deg = table.Number(r, table.Column({"yaw_deg"}));
    row.pose.pitch_deg = table.Number(r, table.Column({"pitch_deg"}));
    row.pose.roll_deg = table.Number(r, table.Column({"roll_deg"}));
    row.camera_altitude_m = table.Number(r, table.Column({"cam_alt_m"}));
    rows.push_back(row);
  }
  return rows;
}

// Re-projects the principal point of every truth.csv row with the stored pose and camera.yaml.
void CheckTruthIsExact(const std::string& folder, std::size_t expected_frames,
                       double min_tilt_seen_deg) {
  const Camera camera = Camera::Load(folder + "/camera.yaml");
  const std::vector<TruthRow> rows = ReadTruth(folder + "/truth.csv");
  REQUIRE(rows.size() == expected_frames);
  double worst = 0, largest_tilt = 0;
  for (const TruthRow& row : rows) {
    const LatLon centre = FrameCentre(camera, row.pose);
    worst = std::max(
        {worst, std::abs(centre.lat - row.centre.lat), std::abs(centre.lon - row.centre.lon)});
    // Independently: the centre is height * tan(tilt) from the point below the camera.
    const double tilt = std::acos(std::cos((row.pose.pitch_deg + 90) * kDegree) *
                                  std::cos(row.pose.roll_deg * kDegree));
    CHECK(GeodesicDistance(row.pose.position, row.centre) ==
          Approx(row.pose.height_m * std::tan(tilt)).margin(1e-3));
    largest_tilt = std::max(largest_tilt, tilt / kDegree);
    CHECK(fs::exists(folder + "/frames/" + row.frame));
  }
  CHECK(worst < 1e-6);
  CHECK(worst < 1e-9);  // in fact, to the CSV's 10 decimals
  CHECK(largest_tilt >= min_tilt_seen_deg);
}

// The mean absolute difference between a frame's 15 x 15 pixels around `centre` (default: the
// principal point) and the map sampled where those pixels' rays land, moved by `shift` map pixels.
double PatchDifference(const Camera& camera, const CameraPose& pose, const GeoMap& map,
                       const cv::Mat& map_image, const cv::Mat& frame, cv::Point2d shift = {0, 0},
                       std::optional<cv::Point> centre = std::nullopt) {
  const cv::Point middle = centre ? *centre
                                  : cv::Point(static_cast<int>(std::round(camera.cx)),
                                              static_cast<int>(std::round(camera.cy)));
  const PoseGeometry geometry(camera, pose);
  double sum = 0;
  int count = 0;
  for (int dy = -7; dy <= 7; ++dy) {
    for (int dx = -7; dx <= 7; ++dx) {
      const cv::Point2d pixel(middle.x + dx, middle.y + dy);
      const cv::Point2d at = map.Wgs84ToPixel(*geometry.PixelToWgs84(pixel)) + shift;
      const cv::Vec3d expected = test::Bilinear(map_image, at);
      const cv::Vec3b actual =
          frame.at<cv::Vec3b>(static_cast<int>(pixel.y), static_cast<int>(pixel.x));
      for (int c = 0; c < 3; ++c) sum += std::abs(actual[c] - expected[c]);
      count += 3;
    }
  }
  return sum / count;
}

TEST_CASE("Simulator: truth re-projects to the stored lat/lon to 1e-6 deg", "[simulation]") {
  const test::MapCrs crs = GENERATE(test::MapCrs::kUtm, test::MapCrs::kGeographic);
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, crs));
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.frames = 10;
  options.flight.path = PathKind::kRandomWalk;
  options.flight.heading = HeadingMode::kRandom;
  options.flight.max_tilt_deg = 12;
  options.camera.k1 = -0.05;
  options.flight.ground_altitude_m = 25;
  const SimulationReport report = Simulate(map, options, dir.File("out"));
  CHECK(report.frames == 10);
  CheckTruthIsExact(dir.File("out"), 10, 4.0);
  for (const TruthRow& row : ReadTruth(dir.File("out/truth.csv"))) {
    CHECK(row.camera_altitude_m == Approx(row.pose.height_m + 25).margin(1e-3));
    CHECK(map.extent().Contains(row.centre));
  }
}

TEST_CASE("Simulator: the frame centre shows the map at the truth position", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm));
  const cv::Mat map_image = map.Read({0, 0, map.width(), map.height()}).image;
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.heading = HeadingMode::kRandom;
  options.flight.max_tilt_deg = 8;
  options.camera.k1 = -0.05;
  options.flight.frames = 6;
  FlightSimulator simulator(map, options);
  SimulatedFrame frame;
  int frames = 0;
  while (simulator.Next(&frame)) {
    ++frames;
    REQUIRE(frame.image.size() == cv::Size(160, 120));
    const PoseGeometry geometry(simulator.camera(), frame.pose);
    // The principal point's ray lands on the truth.
    const LatLon centre = *geometry.PixelToWgs84({simulator.camera().cx, simulator.camera().cy});
    CHECK(GeodesicDistance(centre, frame.centre) < 1e-6);
    const double difference =
        PatchDifference(simulator.camera(), frame.pose, map, map_image, frame.image);
    const double shifted =
        PatchDifference(simulator.camera(), frame.pose, map, map_image, frame.image, {2, 1});
    CHECK(difference < 3);
    CHECK(shifted > 3 * difference);
    // Near the corners too, where lens distortion and tilt matter most.
    for (const cv::Point corner :
         {cv::Point(8, 8), cv::Point(151, 8), cv::Point(8, 111), cv::Point(151, 111)}) {
      const double at_corner = PatchDifference(simulator.camera(), frame.pose, map, map_image,
                                               frame.image, {0, 0}, corner);
      CHECK(at_corner < 4);  // JPEG subsamples chroma: a little more than at the centre
      CHECK(PatchDifference(simulator.camera(), frame.pose, map, map_image, frame.image, {2, 1},
                            corner) > 2.5 * at_corner);
    }
  }
  CHECK(frames == 6);
}

TEST_CASE("Simulator: bundled brighton orthophoto with small, low frames", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  SimulationOptions options = test::SmallCleanOptions();
  options.camera.hfov_deg = 60;
  options.flight.altitude_min_m = 20;
  options.flight.altitude_max_m = 25;
  options.flight.frames = 5;
  options.flight.max_tilt_deg = 5;
  options.flight.speed_mps = 5;
  const SimulationReport report = Simulate(map, options, dir.File("out"));
  CHECK(report.frames == 5);
  CheckTruthIsExact(dir.File("out"), 5, 0.5);
  const Camera camera = Camera::Load(dir.File("out/camera.yaml"));
  const cv::Mat map_image = map.Read({0, 0, map.width(), map.height()}).image;
  for (const TruthRow& row : ReadTruth(dir.File("out/truth.csv"))) {
    const cv::Mat frame = cv::imread(dir.File("out/frames/" + row.frame));
    CHECK(PatchDifference(camera, row.pose, map, map_image, frame) < 6);
  }
}

TEST_CASE("Simulator: the same seed gives the same bytes, another seed others", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kGeographic));
  SimulationOptions options;  // realistic: every effect and change on
  options.camera.width = 160;
  options.camera.height = 120;
  options.flight.altitude_min_m = 30;
  options.flight.altitude_max_m = 40;
  options.flight.frames = 5;
  options.change.regions_per_km2 = 3000;
  options.meta.heading = true;
  options.meta.altitude_noise_m = 0.5;
  options.map_degradation.resolution_m = 1.5;
  options.seed = 5;
  Simulate(map, options, dir.File("a"));
  Simulate(map, options, dir.File("b"));
  options.seed = 6;
  Simulate(map, options, dir.File("c"));
  int compared = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir.File("a"))) {
    if (!entry.is_regular_file()) continue;
    const fs::path relative = fs::relative(entry.path(), dir.File("a"));
    INFO(relative.string());
    CHECK(test::ReadFile(entry.path().string()) ==
          test::ReadFile((dir.path() / "b" / relative).string()));
    ++compared;
  }
  CHECK(compared == 5 + 5);  // frames, truth, meta, camera, config, map
  CHECK(test::ReadFile(dir.File("a/truth.csv")) != test::ReadFile(dir.File("c/truth.csv")));
  CHECK(test::ReadFile(dir.File("a/frames/frame_0000.jpg")) !=
        test::ReadFile(dir.File("c/frames/frame_0000.jpg")));
  CHECK(test::ReadFile(dir.File("a/meta.csv")) != test::ReadFile(dir.File("c/meta.csv")));
}

TEST_CASE("Simulator: a blackout records black frames, dropped frames leave gaps",
          "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kGeographic));
  SimulationOptions options;
  options.camera.width = 160;
  options.camera.height = 120;
  options.flight.altitude_min_m = 30;
  options.flight.altitude_max_m = 40;
  options.flight.frames = 12;
  options.seed = 3;
  Simulate(map, options, dir.File("plain"));
  options.flight.blackout_start = 3;
  options.flight.blackout_frames = 2;
  options.flight.drop_probability = 0.3;
  Simulate(map, options, dir.File("gaps"));
  const std::vector<TruthRow> plain = ReadTruth(dir.File("plain/truth.csv"));
  const std::vector<TruthRow> gaps = ReadTruth(dir.File("gaps/truth.csv"));
  REQUIRE(plain.size() == 12);
  CHECK(gaps.size() < 12);  // some dropped: neither image nor rows
  CHECK(gaps.size() > 4);
  std::size_t p = 0;
  for (const TruthRow& row : gaps) {  // the same flight, with gaps
    while (plain[p].frame != row.frame) ++p;
    CHECK(row.centre.lat == plain[p].centre.lat);
    const cv::Mat image = cv::imread(dir.File("gaps/frames/" + row.frame), cv::IMREAD_COLOR);
    cv::Scalar mean, stddev;
    cv::meanStdDev(image, mean, stddev);
    const bool black = row.frame == "frame_0003.jpg" || row.frame == "frame_0004.jpg";
    INFO(row.frame);
    CHECK((mean[0] < 1) == black);
  }
  int files = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir.File("gaps/frames"))) {
    files += entry.is_regular_file();
  }
  CHECK(files == static_cast<int>(gaps.size()));
  options.flight.drop_probability = 1;
  GLVL_CHECK_THROWS(Simulate(map, options, dir.File("bad")), std::invalid_argument,
                    "FlightOptions.drop_probability = 1, must be in [0, 1)");
}

TEST_CASE("Simulator: frames never show area outside the map or in its holes", "[simulation]") {
  test::TempDir dir;
  const GeoMap map =
      GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kGeographic, /*holes=*/true));
  const MapPatch full = map.Read({0, 0, map.width(), map.height()});
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.frames = 20;
  options.flight.speed_mps = 6;
  options.flight.heading = HeadingMode::kRandom;
  options.flight.max_tilt_deg = 10;
  options.flight.max_pose_tries = 6;
  FlightSimulator simulator(map, options);
  SimulatedFrame frame;
  while (simulator.Next(&frame)) {
    INFO(frame.name);
    // No black (no-data) pixel: the map's texture is never darker than 30.
    cv::Mat dark;
    cv::inRange(frame.image, cv::Scalar(0, 0, 0), cv::Scalar(12, 12, 12), dark);
    CHECK(cv::countNonZero(dark) == 0);
    // Every outline pixel's ray lands on valid map pixels.
    const PoseGeometry geometry(simulator.camera(), frame.pose);
    int invalid = 0;
    for (int u = 0; u < 160; u += 8) {
      for (int v : {0, 119}) {
        for (const cv::Point2d& pixel :
             {cv::Point2d(u, v), cv::Point2d(v * 159 / 119.0, u * 0.75)}) {
          const cv::Point2d at = map.Wgs84ToPixel(*geometry.PixelToWgs84(pixel));
          const cv::Point nearest(static_cast<int>(std::lround(at.x)),
                                  static_cast<int>(std::lround(at.y)));
          invalid += !cv::Rect(0, 0, map.width(), map.height()).contains(nearest) ||
                     full.mask.at<uchar>(nearest) == 0;
        }
      }
    }
    CHECK(invalid == 0);
  }
  const SimulationReport& report = simulator.report();
  CHECK(report.frames == 20);
  CHECK(report.poses_on_holes > 0);  // the lawnmower crossed the holes: rejection was exercised
}

TEST_CASE("Simulator: bad options and maps too small give clear errors", "[simulation]") {
  test::TempDir dir;
  const GeoMap brighton = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  SimulationOptions options;  // 1024 x 768 frames at 100-150 m: far too big for 106 m x 106 m
  GLVL_CHECK_THROWS(FlightSimulator(brighton, options), std::invalid_argument,
                    "FlightOptions.altitude_max_m = 150 m is too high for the map");
  GLVL_CHECK_THROWS(FlightSimulator(brighton, options), std::invalid_argument, "fly at most");
  options.flight.altitude_min_m = -5;
  GLVL_CHECK_THROWS(FlightSimulator(brighton, options), std::invalid_argument,
                    "FlightOptions.altitude_min_m = -5, must be > 0");
  options = test::SmallCleanOptions();
  options.camera.hfov_deg = 160;
  GLVL_CHECK_THROWS(FlightSimulator(brighton, options), std::invalid_argument,
                    "must be < 80 (narrow the field of view or reduce the tilt)");
  options = test::SmallCleanOptions();
  options.flight.area = {10, 10, 10.1, 10.1};
  GLVL_CHECK_THROWS(FlightSimulator(brighton, options), std::invalid_argument,
                    "does not overlap the map");
  GLVL_CHECK_THROWS(Simulate(brighton, options, dir.File("out")), std::invalid_argument,
                    "does not overlap");
  CHECK_FALSE(fs::exists(dir.File("out")));  // nothing written for bad options

  // An area around a hole: every footprint touches it.
  const GeoMap holes =
      GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm, /*holes=*/true));
  const LatLon hole = holes.PixelToWgs84({210, 245});
  const double lat = 40 / 111300.0, lon = 40 / (111300.0 * std::cos(hole.lat * kDegree));
  options = test::SmallCleanOptions();
  options.flight.area = {hole.lat - lat, hole.lon - lon, hole.lat + lat, hole.lon + lon};
  options.flight.max_skipped_positions = 3;
  options.flight.max_pose_tries = 4;
  FlightSimulator simulator(holes, options);
  SimulatedFrame frame;
  GLVL_CHECK_THROWS(simulator.Next(&frame), std::runtime_error,
                    "no valid pose for frame 0 at 4 consecutive path positions");
}

TEST_CASE("Simulator: output files", "[simulation]") {
  test::TempDir dir;
  const GeoMap map = GeoMap::Open(test::WriteSyntheticMap(dir, test::MapCrs::kUtm));
  SimulationOptions options = test::SmallCleanOptions();
  options.flight.frames = 3;
  options.meta.heading = true;
  options.camera.k1 = 0.02;
  const std::string out = dir.File("out");
  fs::create_directories(out + "/frames");
  test::WriteText(out + "/frames/frame_0099.jpg", "stale");
  test::WriteText(out + "/frames/notes.txt", "kept");
  const SimulationReport report = Simulate(map, options, out);
  CHECK(report.BriefReport().find("3 frames") == 0);
  CHECK_FALSE(fs::exists(out + "/frames/frame_0099.jpg"));
  CHECK(fs::exists(out + "/frames/notes.txt"));

  const std::string truth = test::ReadFile(out + "/truth.csv");
  CHECK(truth.substr(0, truth.find('\n')) ==
        "frame,lat,lon,rel_alt_m,yaw_deg,pitch_deg,roll_deg,cam_lat,cam_lon,cam_alt_m");
  const CsvTable meta = CsvTable::Read(out + "/meta.csv");
  CHECK(meta.columns() == std::vector<std::string>{"frame", "rel_alt_m", "yaw_deg"});
  REQUIRE(meta.rows() == 3);
  const std::vector<TruthRow> rows = ReadTruth(out + "/truth.csv");
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(meta.Text(i, 0) == FrameName(static_cast<int>(i), 3));
    CHECK(meta.Number(i, 1) == Approx(rows[i].pose.height_m).margin(0.01));
    CHECK(meta.Number(i, 2) == Approx(rows[i].pose.yaw_deg).margin(0.01));
    const cv::Mat image = cv::imread(out + "/frames/" + meta.Text(i, 0));
    CHECK(image.size() == cv::Size(160, 120));
  }
  const Camera camera = Camera::Load(out + "/camera.yaml");
  const Camera expected = options.camera.ToCamera();
  CHECK(camera.width == 160);
  CHECK(camera.fx == expected.fx);
  CHECK(camera.cy == expected.cy);
  CHECK(camera.k1 == 0.02);
  CHECK_FALSE(fs::exists(out + "/map.tif"));  // no degradation asked

  // config.yaml reproduces the run.
  Config config = Config::Load(out + "/config.yaml");
  const SimulationOptions again = SimulationOptions::FromConfig(config);
  Simulate(map, again, dir.File("again"));
  CHECK(test::ReadFile(dir.File("again/truth.csv")) == truth);
  CHECK(FrameName(7, 50) == "frame_0007.jpg");
  CHECK(FrameName(7, 20000) == "frame_00007.jpg");
}

}  // namespace
}  // namespace glvl
