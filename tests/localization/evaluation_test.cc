#include "libglvl/localization/evaluation.h"

#include <fstream>
#include <stdexcept>

#include "libglvl/localization/outputs.h"
#include "libglvl/util/csv.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

FrameResult Result(const std::string& frame, bool success, double lat, double lon, double sigma,
                   double time) {
  FrameResult result;
  result.frame = frame;
  result.fix.success = success;
  result.fix.lat = lat;
  result.fix.lon = lon;
  result.fix.sigma_m = sigma;
  result.fix.pl_m = 4 * sigma;
  result.fix.time_s = time;
  if (!success) result.fix.reason = "no match, really";
  return result;
}

// What LocalizeFlight makes of a cold-start fix: it is also the frame's map fix.
void MakeCold(std::vector<FrameResult>* results) {
  for (FrameResult& result : *results) {
    result.map_fix = result.fix;
    result.map_searched = true;
    result.source = result.fix.success ? FixSource::kMap : FixSource::kNone;
  }
}

TEST_CASE("Evaluation: errors and summary statistics are known answers", "[localization]") {
  const LatLon origin{60.4, 22.46};
  std::map<std::string, LatLon> truth;
  std::vector<FrameResult> results;
  // Errors 1, 2, 3, 4 and 20 m north of the truth, and one failure.
  const double errors[] = {1, 2, 3, 4, 20};
  for (int i = 0; i < 5; ++i) {
    const std::string name = "f" + std::to_string(i);
    truth[name] = origin;
    const LatLon fix = GeodesicDestination(origin, 0, errors[i]);
    results.push_back(Result(name, true, fix.lat, fix.lon, 2.5, 0.1 * (i + 1)));
  }
  truth["f5"] = origin;
  results.push_back(Result("f5", false, 0, 0, 0, 0.6));
  results.push_back(Result("no_truth", true, 1, 1, 1, 0.7));
  results.push_back(Result("not_trusted", false, 0, 0, 0, 0.8));
  results.back().fix.rejected = true;
  MakeCold(&results);
  // A tracked frame: moved by odometry, its map search gated.
  results.push_back(Result("tracked", true, origin.lat, origin.lon, 1, 0.9));
  results.back().source = FixSource::kOdometry;
  results.back().map_status = "gated: 40 m from the track";
  truth["tracked"] = origin;
  ScoreResults(truth, &results);
  CHECK(results[2].error_m == Approx(3.0).margin(1e-6));
  CHECK_FALSE(results[6].has_truth);
  const Summary summary = Summarize(results, 1.5);
  CHECK(summary.frames == 9);
  CHECK(summary.localized == 7);
  CHECK(summary.ale_m == Approx(5.0).margin(1e-6));  // errors 1, 2, 3, 4, 20 and 0
  CHECK(summary.median_m == Approx(2.5).margin(1e-6));
  CHECK(summary.p90_m == Approx(4 + 0.5 * 16).margin(1e-6));
  CHECK(summary.within_5m_pct == Approx(100.0 * 5 / 7));  // the failure counts against
  CHECK(summary.within_10m_pct == Approx(100.0 * 5 / 7));
  CHECK(summary.within_sigma_pct == Approx(100.0 * 3 / 6));
  CHECK(summary.within_pl_pct == Approx(100.0 * 5 / 6));  // pl 10 m: all but the 20 m one
  CHECK(summary.false_fixes == 1);                         // 20 m > max(5 m, 3 * 2.5 m)
  CHECK(summary.rejected == 1);
  CHECK(summary.map_fixes == 6);  // the cold ones; the tracked frame's search gave none
  CHECK(summary.from_map == 6);
  CHECK(summary.from_odometry == 1);
  CHECK(summary.from_predicted == 0);
  CHECK(summary.gated == 1);
  CHECK(summary.median_time_s == Approx(0.5));
  CHECK(summary.mean_time_s == Approx(0.5));
  CHECK(summary.index_time_s == 1.5);
  const std::string json = summary.ToJson();
  for (const char* key :
       {"\"frames\": 9", "\"localized\": 7", "\"ale_m\": 5.0000", "\"median_m\"", "\"p90_m\"",
        "\"within_5m_pct\"", "\"within_10m_pct\"", "\"within_pl_pct\": 83.33",
        "\"false_fixes\": 1", "\"rejected\": 1", "\"map_fixes\": 6", "\"from_map\": 6",
        "\"from_odometry\": 1", "\"from_predicted\": 0", "\"gated\": 1", "\"median_time_s\"",
        "\"mean_time_s\"", "\"index_time_s\": 1.500"}) {
    CHECK(json.find(key) != std::string::npos);
  }
}

TEST_CASE("Evaluation: truth CSV errors name file and line", "[localization]") {
  test::TempDir dir;
  test::WriteText(dir.File("truth.csv"), "frame,lat,lon\na.jpg,60.4,22.46\nb.jpg,95,22\n");
  GLVL_CHECK_THROWS(ReadTruthCsv(dir.File("truth.csv")), std::invalid_argument,
                    "truth.csv:3: 95.0000000, 22.0000000 is not a WGS 84 position");
  test::WriteText(dir.File("cols.csv"), "frame,x,y\na.jpg,1,2\n");
  GLVL_CHECK_THROWS(ReadTruthCsv(dir.File("cols.csv")), std::invalid_argument, "no column lat");
}

TEST_CASE("Outputs: fixes.csv reads back with the same values", "[localization]") {
  test::TempDir dir;
  std::vector<FrameResult> results = {Result("a, b.jpg", true, 60.123456789, 22.5, 0.75, 0.125),
                                      Result("c.jpg", false, 0, 0, 0, 0.5),
                                      Result("d.jpg", false, 60.1, 22.5, 0.75, 0.5)};
  results[0].fix.heading_deg = 123.45;
  results[0].fix.inliers = 42;
  results[0].fix.pl_m = 4.6;
  results[0].fix.confidence = 0.9875;
  results[2].fix.rejected = true;  // an integrity rejection: its confidence, not its position
  results[2].fix.confidence = 0.25;
  MakeCold(&results);
  results[0].has_truth = true;
  results[0].error_m = 1.25;
  results[0].map_error_m = 1.25;
  // A tracked frame moved by odometry without a map search: no confidence or inliers of its own.
  results.push_back(Result("e.jpg", true, 60.2, 22.5, 3.5, 0.05));
  results.back().source = FixSource::kOdometry;
  results.back().fix.inliers = 0;
  results.back().map_status = "not searched";
  WriteFixesCsv(dir.File("fixes.csv"), results, true);
  const CsvTable table = CsvTable::Read(dir.File("fixes.csv"));
  CHECK(table.columns() ==
        std::vector<std::string>{"frame", "lat", "lon", "heading_deg", "sigma_m", "pl_m",
                                 "confidence", "inliers", "success", "source", "reason",
                                 "map_lat", "map_lon", "map_sigma_m", "map_status", "time_s",
                                 "error_m", "map_error_m"});
  REQUIRE(table.rows() == 4);
  CHECK(table.Text(0, 0) == "a, b.jpg");
  CHECK(table.Number(0, 1) == Approx(60.123456789).margin(1e-9));
  CHECK(table.Number(0, 3) == Approx(123.45));
  CHECK(table.Number(0, 5) == Approx(4.6));
  CHECK(table.Number(0, 6) == Approx(0.9875));
  CHECK(table.Number(0, 7) == 42);
  CHECK(table.Text(0, 8) == "1");
  CHECK(table.Text(0, 9) == "map");
  CHECK(table.Number(0, 11) == Approx(60.123456789).margin(1e-9));  // the map fix itself
  CHECK(table.Number(0, 13) == Approx(0.75));
  CHECK(table.Number(0, 16) == Approx(1.25));
  CHECK(table.Number(0, 17) == Approx(1.25));
  CHECK(table.Text(1, 8) == "0");
  CHECK(table.Text(1, 9) == "none");
  CHECK(table.Text(1, 10) == "no match, really");
  CHECK(table.Text(1, 1).empty());
  CHECK(table.Text(1, 6).empty());
  CHECK(table.Text(1, 11).empty());
  CHECK(table.Text(1, 16).empty());
  CHECK(table.Text(2, 1).empty());  // rejected: no position, but the confidence that said no
  CHECK(table.Text(2, 4).empty());
  CHECK(table.Number(2, 6) == Approx(0.25));
  CHECK(table.Text(3, 9) == "odometry");
  CHECK(table.Number(3, 4) == Approx(3.5));
  CHECK(table.Text(3, 6).empty());
  CHECK(table.Text(3, 7).empty());
  CHECK(table.Text(3, 11).empty());
  CHECK(table.Text(3, 14) == "not searched");
  WriteTrackGeoJson(dir.File("track.geojson"), results);
  std::ifstream in(dir.File("track.geojson"));
  const std::string geojson((std::istreambuf_iterator<char>(in)), {});
  CHECK(geojson.find("\"coordinates\": [22.500000000, 60.123456789]") != std::string::npos);
  CHECK(geojson.find("\"frame\": \"a, b.jpg\"") != std::string::npos);
  CHECK(geojson.find("\"pl_m\": 4.600, \"confidence\": 0.9875") != std::string::npos);
  CHECK(geojson.find("\"source\": \"map\"") != std::string::npos);
  CHECK(geojson.find("\"source\": \"odometry\"") != std::string::npos);
  CHECK(geojson.find("c.jpg") == std::string::npos);
  CHECK(geojson.find("map_fix") == std::string::npos);  // cold: each map fix is the point itself
  // Tracked, a frame whose map fix was gated: that fix is a point of its own.
  results[3].map_fix = results[3].fix;
  results[3].map_fix.lat = 60.2001;
  results[3].map_status = "gated: 11 m from the track";
  WriteTrackGeoJson(dir.File("tracked.geojson"), results);
  std::ifstream tracked_in(dir.File("tracked.geojson"));
  const std::string tracked((std::istreambuf_iterator<char>(tracked_in)), {});
  CHECK(tracked.find("\"coordinates\": [22.500000000, 60.200100000]}, \"properties\": "
                     "{\"frame\": \"e.jpg\", \"kind\": \"map_fix\", \"map_status\": \"gated: "
                     "11 m from the track\"") != std::string::npos);
  CHECK(geojson.find("d.jpg") == std::string::npos);
}

}  // namespace
}  // namespace glvl
