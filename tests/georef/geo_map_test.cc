#include "libglvl/georef/geo_map.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/georef/raster_writer.h"
#include "libglvl/testing/synthetic_map.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// Pixel -> WGS 84 -> pixel over a grid that includes the corners and fractional positions.
void CheckRoundTrip(const GeoMap& map) {
  double worst = 0;
  for (double fx : {0.0, 0.013, 0.25, 0.5, 0.777, 1.0}) {
    for (double fy : {0.0, 0.31, 0.5, 0.999, 1.0}) {
      const cv::Point2d pixel(-0.5 + fx * map.width(), -0.5 + fy * map.height());
      const cv::Point2d back = map.Wgs84ToPixel(map.PixelToWgs84(pixel));
      worst = std::max(worst, cv::norm(back - pixel));
    }
  }
  CHECK(worst < 1e-6);
}

// A textured test image: smooth gradients plus seeded random blocks.
cv::Mat TestImage(int width, int height, int channels) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(x % 256, y % 256, (x * 7 + y * 3) % 256);
    }
  }
  cv::RNG rng(7);
  for (int i = 0; i < 40; ++i) {
    const cv::Point a(rng.uniform(0, width), rng.uniform(0, height));
    cv::rectangle(image, a, a + cv::Point(rng.uniform(3, 30), rng.uniform(3, 30)),
                  cv::Scalar(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 255)), -1);
  }
  if (channels == 1) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  return image;
}

std::string EpsgWkt(int code) {
  OGRSpatialReference srs;
  srs.importFromEPSG(code);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string text = wkt;
  CPLFree(wkt);
  return text;
}

TEST_CASE("GeoMap: brighton orthophoto, UTM 15N GeoTIFF", "[georef]") {
  const GeoMap map = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  CHECK(map.width() == 212);
  CHECK(map.height() == 212);
  CHECK(map.channels() == 3);
  CHECK(map.crs().Name() == "WGS 84 / UTM zone 15N");
  CHECK(map.crs().Authority() == "EPSG:32615");
  CHECK(map.meters_per_pixel() == Approx(0.5).margin(0.005));
  CHECK(map.tile_count() == 0);
  CheckRoundTrip(map);
  // The camera position of DJI_0019 (truth.csv) lies on the map; DJI_0018's is 5 m west of it.
  const GeoBounds extent = map.extent();
  CHECK(extent.Contains({46.84269067, -91.99442728}));
  CHECK_FALSE(extent.Contains({46.84260708, -91.99455989}));
  CHECK(extent.max_lat - extent.min_lat == Approx(106.0 / 111180).epsilon(0.02));
  // gdalinfo: upper-left corner 576667.263, 5188223.148 is 46d50'35.28"N, 91d59'40.18"W.
  const LatLon corner = map.PixelToWgs84({-0.5, -0.5});
  CHECK(corner.lat == Approx(46 + 50 / 60.0 + 35.28 / 3600).margin(1e-5));
  CHECK(corner.lon == Approx(-(91 + 59 / 60.0 + 40.18 / 3600)).margin(1e-5));
}

TEST_CASE("GeoMap: generated EPSG:4326 GeoTIFF", "[georef]") {
  test::TempDir dir;
  const std::string path = dir.File("geographic.tif");
  const GeoTransform gt = GeoTransform::NorthUp(22.46, 60.41, 22.47, 60.405, 400, 300);
  WriteGeoTiff(path, TestImage(400, 300, 3), gt, "EPSG:4326");
  const GeoMap map = GeoMap::Open(path);
  CHECK(map.crs().IsGeographic());
  CHECK(map.crs().Authority() == "EPSG:4326");
  // Pixel centre (0, 0) is half a pixel in from the corner; lat and lon are not swapped.
  const LatLon first = map.PixelToWgs84({0, 0});
  CHECK(first.lat == Approx(60.41 - 0.5 * 0.005 / 300).margin(1e-12));
  CHECK(first.lon == Approx(22.46 + 0.5 * 0.01 / 400).margin(1e-12));
  CheckRoundTrip(map);
  // 0.01 deg of longitude at 60.4 N is about 551 m over 400 px.
  CHECK(map.ground_resolution().x == Approx(551.0 / 400).epsilon(0.01));
  CHECK(map.ground_resolution().y == Approx(556.6 / 300).epsilon(0.01));
}

TEST_CASE("GeoMap: image with a world file, with and without .prj", "[georef]") {
  test::TempDir dir;
  const std::string png = dir.File("ortho.png");
  cv::imwrite(png, TestImage(120, 80, 3));
  // World file: x size, rotation, rotation, y size, x and y of the top-left pixel's CENTRE.
  test::WriteText(dir.File("ortho.pgw"), "0.5\n0\n0\n-0.5\n576667.5\n5188223.0\n");
  GLVL_CHECK_THROWS(GeoMap::Open(png), std::invalid_argument, "has a geotransform but no CRS");
  const GeoMap with_option = GeoMap::Open(png, GeoMapOptions{"EPSG:32615"});
  CHECK(with_option.crs().Authority() == "EPSG:32615");
  test::WriteText(dir.File("ortho.prj"), EpsgWkt(32615));
  const GeoMap map = GeoMap::Open(png);
  CHECK(map.crs().Name() == "WGS 84 / UTM zone 15N");
  CHECK(map.geo_transform().Apply({0, 0}).x == Approx(576667.5).margin(1e-9));
  CHECK(map.geo_transform().Apply({0, 0}).y == Approx(5188223.0).margin(1e-9));
  CHECK(map.meters_per_pixel() == Approx(0.5).margin(0.001));
  CheckRoundTrip(map);
}

TEST_CASE("GeoMap: a VRT opens like its source", "[georef]") {
  test::TempDir dir;
  const std::string tif = dir.File("source.tif");
  const GeoTransform gt = GeoTransform::NorthUp(576600, 5188300, 576700, 5188200, 200, 200);
  WriteGeoTiff(tif, TestImage(200, 200, 1), gt, "EPSG:32615");
  GDALAllRegister();
  GDALDataset* source = GDALDataset::Open(tif.c_str(), GDAL_OF_RASTER);
  REQUIRE(source != nullptr);
  GDALDataset* vrt = GetGDALDriverManager()->GetDriverByName("VRT")->CreateCopy(
      dir.File("map.vrt").c_str(), source, FALSE, nullptr, nullptr, nullptr);
  GDALClose(vrt);
  GDALClose(source);
  const GeoMap map = GeoMap::Open(dir.File("map.vrt"));
  const GeoMap original = GeoMap::Open(tif);
  CHECK(map.channels() == 1);
  CHECK(map.PixelToWgs84({10, 20}).lat == original.PixelToWgs84({10, 20}).lat);
  const cv::Rect window(30, 40, 50, 60);
  CHECK(cv::norm(map.Read(window).image, original.Read(window).image, cv::NORM_INF) == 0);
  CheckRoundTrip(map);
}

TEST_CASE("GeoMap: one image with lower-left and upper-right corners", "[georef]") {
  test::TempDir dir;
  const std::string png = dir.File("satellite.png");
  cv::imwrite(png, TestImage(200, 100, 3));
  const GeoMap map = GeoMap::FromCorners(png, {10.0, 20.0}, {10.001, 20.002});
  CHECK(map.width() == 200);
  CHECK(map.height() == 100);
  const LatLon top_left = map.PixelToWgs84({-0.5, -0.5});
  CHECK(top_left.lat == Approx(10.001).margin(1e-12));
  CHECK(top_left.lon == Approx(20.0).margin(1e-12));
  const LatLon bottom_right = map.PixelToWgs84({199.5, 99.5});
  CHECK(bottom_right.lat == Approx(10.0).margin(1e-12));
  CHECK(bottom_right.lon == Approx(20.002).margin(1e-12));
  CheckRoundTrip(map);
  // The mosaic keeps the image's pixels exactly.
  const cv::Mat image = cv::imread(png);
  CHECK(cv::norm(map.Read({0, 0, 200, 100}).image, image, cv::NORM_INF) == 0);
  GLVL_CHECK_THROWS(GeoMap::FromCorners(png, {10.001, 20.0}, {10.0, 20.002}), std::invalid_argument,
                    "must be north-west of");
}

TEST_CASE("GeoMap: windowed reads equal the same region of a full read", "[georef]") {
  const GeoMap map = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  const MapPatch full = map.Read({0, 0, map.width(), map.height()});
  REQUIRE(full.image.type() == CV_8UC3);
  const cv::Rect window(37, 51, 64, 40);
  const MapPatch part = map.Read(window);
  CHECK(cv::norm(part.image, full.image(window), cv::NORM_INF) == 0);
  CHECK(cv::norm(part.mask, full.mask(window), cv::NORM_INF) == 0);
  // A window reaching past the edge: zero and masked outside, identical inside.
  const cv::Rect edge(180, -10, 50, 40);
  const MapPatch outside = map.Read(edge);
  const cv::Rect inside = edge & cv::Rect(0, 0, map.width(), map.height());
  const cv::Rect local = inside - edge.tl();
  CHECK(cv::norm(outside.image(local), full.image(inside), cv::NORM_INF) == 0);
  CHECK(cv::countNonZero(outside.mask) == cv::countNonZero(full.mask(inside)));
  CHECK(cv::countNonZero(outside.mask(cv::Rect(0, 0, 50, 10))) == 0);
  // Entirely off the map: all masked.
  CHECK(cv::countNonZero(map.Read({500, 500, 20, 20}).mask) == 0);
}

TEST_CASE("GeoMap: reduced-resolution reads average like cv::INTER_AREA", "[georef]") {
  test::TempDir dir;
  const std::string tif = dir.File("map.tif");
  const cv::Mat image = TestImage(240, 160, 3);
  WriteGeoTiff(tif, image, GeoTransform::NorthUp(0, 160, 240, 0, 240, 160), "EPSG:32615");
  const GeoMap map = GeoMap::Open(tif);
  const MapPatch half = map.Read({40, 20, 160, 120}, {80, 60});
  cv::Mat expected;
  cv::resize(image(cv::Rect(40, 20, 160, 120)), expected, {80, 60}, 0, 0, cv::INTER_AREA);
  CHECK(cv::norm(half.image, expected, cv::NORM_INF) <= 1);
  CHECK(cv::countNonZero(half.mask) == 80 * 60);
}

TEST_CASE("GeoMap: bad input names the file and the fault", "[georef]") {
  test::TempDir dir;
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("absent.tif")), std::runtime_error,
                    "absent.tif': no such file");
  test::WriteText(dir.File("corrupt.tif"), "II*\x00 this is not a TIFF at all");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("corrupt.tif")), std::runtime_error,
                    "corrupt.tif': not a readable raster");
  cv::imwrite(dir.File("plain.png"), TestImage(50, 50, 3));
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("plain.png")), std::invalid_argument,
                    "plain.png' has no georeference");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("plain.png"), GeoMapOptions{"EPSG:99999999"}),
                    std::invalid_argument, "no georeference");
  const GeoMap map = GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"));
  GLVL_CHECK_THROWS(map.Read({0, 0, 0, 10}), std::invalid_argument, "empty read window");
}

TEST_CASE("GeoMap: tile sets with holes, wrong columns and bad corners", "[georef]") {
  test::TempDir dir;
  // Two 100 x 100 tiles side by side and a third listed but absent.
  cv::imwrite(dir.File("a.png"), TestImage(100, 100, 3));
  cv::imwrite(dir.File("b.png"), TestImage(100, 100, 3));
  test::WriteText(dir.File("map.csv"),
                  "Filename, Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_long\n"
                  "\"a.png\",  60.4010,  22.4000,  60.4000,  22.4020\n"
                  "\"b.png\",  60.4010,  22.4020,  60.4000,  22.4040\n"
                  "\"c.png\",  60.4000,  22.4000,  60.3990,  22.4020\n");
  const GeoMap map = GeoMap::Open(dir.File("map.csv"));
  CHECK(map.tile_count() == 3);
  REQUIRE(map.missing_tiles().size() == 1);
  CHECK(map.missing_tiles()[0] == dir.File("c.png"));
  CHECK(map.width() == 200);
  CHECK(map.height() == 200);
  CheckRoundTrip(map);
  const MapPatch patch = map.Read({0, 0, 200, 200});
  CHECK(cv::countNonZero(patch.mask(cv::Rect(0, 0, 200, 100))) == 200 * 100);  // a and b
  CHECK(cv::countNonZero(patch.mask(cv::Rect(0, 100, 100, 100))) == 0);        // hole c
  const cv::Mat a = cv::imread(dir.File("a.png"));
  CHECK(cv::norm(patch.image(cv::Rect(0, 0, 100, 100)), a, cv::NORM_INF) == 0);

  test::WriteText(dir.File("columns.csv"), "name,lat,lon\n\"a.png\",1,2\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("columns.csv")), std::invalid_argument,
                    "columns.csv: no column Top_left_lat");
  test::WriteText(dir.File("text.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "a.png,60.4010,east,60.4000,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("text.csv")), std::invalid_argument,
                    "text.csv:2: column 'Top_left_lon' = 'east' is not a number");
  test::WriteText(dir.File("swapped.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "a.png,60.4000,22.4000,60.4010,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("swapped.csv")), std::invalid_argument,
                    "swapped.csv:2: top-left corner");
  test::WriteText(dir.File("none.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "x.png,60.4010,22.4000,60.4000,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("none.csv")), std::runtime_error,
                    "none of the 1 listed tiles exists");
  // A typo in a hole's corner (04.6000 for 60.4000) would make a mosaic of 5 million rows.
  test::WriteText(dir.File("typo.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "a.png,60.4010,22.4000,60.4000,22.4020\n"
                  "c.png,60.4000,22.4000,04.6000,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("typo.csv")), std::invalid_argument,
                    "typo.csv: the mosaic of its 2 tiles would be 100 x 5580100 px, 2.79e+04 "
                    "times the tiles' own pixels (at most 256): check the corners of tile '" +
                        dir.File("c.png") + "', which spans 55.8 deg of latitude");
  // Far apart, each of the right size: the box between them is mostly empty.
  test::WriteText(dir.File("far.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "a.png,60.4010,22.4000,60.4000,22.4020\n"
                  "b.png,61.4010,22.4000,61.4000,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("far.csv")), std::invalid_argument,
                    "the mosaic of its 2 tiles would be 100 x 100100 px, 500");
  test::WriteText(dir.File("broken.png"), "not a png");
  test::WriteText(dir.File("broken.csv"),
                  "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
                  "broken.png,60.4010,22.4000,60.4000,22.4020\n");
  GLVL_CHECK_THROWS(GeoMap::Open(dir.File("broken.csv")), std::runtime_error,
                    "broken.png' is not a readable image");
}

#if GLVL_HAVE_SHARED_DATA
TEST_CASE("GeoMap: turku satellite tiles from ../shared/data", "[georef][shared]") {
  const GeoMap map = GeoMap::Open(test::SharedPath("turku/tiles/map.csv"));
  CHECK(map.tile_count() == 15);
  REQUIRE(map.missing_tiles().size() == 3);
  CHECK(map.missing_tiles()[0].find("sat_map_07.png") != std::string::npos);
  CHECK(map.crs().Authority() == "EPSG:4326");
  CHECK(map.meters_per_pixel() == Approx(0.1357).margin(0.002));
  CheckRoundTrip(map);
  // The listed top-left corner of tile 00 maps to a pixel corner of the mosaic to within a pixel.
  const cv::Point2d corner = map.Wgs84ToPixel({60.403962, 22.460441});
  CHECK(map.Contains(corner));
  // Tile 07 (absent) is a hole; tile 00 has data.
  const MapPatch hole =
      map.Read(cv::Rect(cv::Point(map.Wgs84ToPixel({60.4048, 22.4659})), cv::Size(8, 8)));
  CHECK(cv::countNonZero(hole.mask) == 0);
  const MapPatch data =
      map.Read(cv::Rect(cv::Point(map.Wgs84ToPixel({60.4032, 22.4622})), cv::Size(8, 8)));
  CHECK(cv::countNonZero(data.mask) == 64);
}
#endif

}  // namespace
}  // namespace glvl

namespace glvl {
namespace {

TEST_CASE("GeoMap: the empty blocks of a sparse GeoTIFF are known empty without a read",
          "[georef]") {
  // 4096 x 4096 px, tiled 256 x 256, SPARSE_OK: only the one block written has data.
  test::TempDir dir;
  const GeoMap map = WriteSparseMap(dir.File("sparse.tif"), {4096, 4096}, {512, 768, 256, 256});
  CHECK(map.MayHaveData({512, 768, 256, 256}));
  CHECK(map.MayHaveData({400, 700, 200, 200}));  // overlaps the written block
  CHECK_FALSE(map.MayHaveData({2048, 2048, 512, 512}));
  CHECK_FALSE(map.MayHaveData({5000, 0, 100, 100}));  // off the map
  CHECK(map.Read({600, 800, 16, 16}).image.at<uchar>(0, 0) > 0);
}

}  // namespace
}  // namespace glvl
