#include "libglvl/georef/tiling.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "libglvl/georef/raster_writer.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// A 1000 x 600 px map at 0.5 m/px in UTM 15N.
GeoMap TestMap(const test::TempDir& dir) {
  const std::string path = dir.File("map.tif");
  cv::Mat image(600, 1000, CV_8UC1, cv::Scalar(128));
  WriteGeoTiff(path, image, GeoTransform::NorthUp(500000, 5200300, 500500, 5200000, 1000, 600),
               "EPSG:32615");
  return GeoMap::Open(path);
}

TEST_CASE("Tiling: metres become pixels and the grid covers the map", "[georef]") {
  test::TempDir dir;
  const GeoMap map = TestMap(dir);
  TilingOptions options;
  options.size = 100;   // m = about 200 px
  options.stride = 50;  // m = about 100 px
  const std::vector<Patch> patches = TileMap(map, options);
  // x origins 0, 100, ..., 700 and the edge 800: 9 columns; y: 0..300 and 400: 5 rows.
  REQUIRE(patches.size() == 9 * 5);
  cv::Mat covered = cv::Mat::zeros(600, 1000, CV_8UC1);
  for (const Patch& patch : patches) {
    CHECK(patch.window.width == 200);
    CHECK(patch.window.height == 200);
    CHECK((patch.window & cv::Rect(0, 0, 1000, 600)) == patch.window);
    covered(patch.window).setTo(255);
    const cv::Point2d centre(patch.window.x + 99.5, patch.window.y + 99.5);
    CHECK(patch.Contains(centre));
    const LatLon expected = map.PixelToWgs84(centre);
    CHECK(patch.centre.lat == Approx(expected.lat).margin(1e-12));
    CHECK(patch.corners[0].lat > patch.corners[3].lat);  // top is north of bottom
    CHECK(patch.corners[1].lon > patch.corners[0].lon);  // right is east of left
  }
  CHECK(cv::countNonZero(covered) == 1000 * 600);
  CHECK(patches.back().window == cv::Rect(800, 400, 200, 200));
  CHECK(patches[10].row == 1);
  CHECK(patches[10].col == 1);
}

TEST_CASE("Tiling: pixel units and maps smaller than a patch", "[georef]") {
  test::TempDir dir;
  const GeoMap map = TestMap(dir);
  TilingOptions options;
  options.unit = TileUnit::kPixels;
  options.size = 2000;
  options.stride = 1000;
  const std::vector<Patch> one = TileMap(map, options);
  REQUIRE(one.size() == 1);
  CHECK(one[0].window == cv::Rect(0, 0, 1000, 600));
}

TEST_CASE("Tiling: invalid options and config keys are errors", "[georef]") {
  TilingOptions options;
  options.stride = 200;
  std::string error;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error ==
        "TilingOptions.stride = 200, must be > 0 and <= size (150) so that patches cover "
        "the map");
  Config config = Config::Parse("tiling:\n  size: 80\n  stride: 40\n  unit: ft\n", "run.yaml");
  Config block = config.Block("tiling");
  GLVL_CHECK_THROWS(TilingOptions::FromConfig(block), std::invalid_argument,
                    "run.yaml: tiling.unit = 'ft', must be one of m, px");
  // A key the tiling does not have is an error too, naming the ones it has.
  Config typo = Config::Parse("tiling:\n  sise: 80\n", "run.yaml");
  Config typo_block = typo.Block("tiling");
  GLVL_CHECK_THROWS(TilingOptions::FromConfig(typo_block), std::invalid_argument,
                    "run.yaml: tiling: unknown key 'sise'; known keys: size, stride, unit");
  Config good = Config::Parse("size: 80\nstride: 40\n");
  const TilingOptions read = TilingOptions::FromConfig(good);
  CHECK(read.size == 80);
  CHECK(read.stride == 40);
  CHECK(read.unit == TileUnit::kMeters);
  CHECK(read.ToConfig().ToYaml() == "size: 80.0\nstride: 40.0\nunit: m\n");
}

}  // namespace
}  // namespace glvl
