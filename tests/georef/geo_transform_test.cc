#include "libglvl/georef/geo_transform.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("GeoTransform: OpenCV pixel centres versus GDAL pixel corners", "[georef]") {
  // 10 x 10 raster, 2 m pixels, top-left corner at (1000, 5000).
  const GeoTransform gt = GeoTransform::NorthUp(1000, 5000, 1020, 4980, 10, 10);
  // OpenCV pixel (0, 0) is the centre of the top-left pixel: 1 m right and down of the corner.
  CHECK(gt.Apply({0, 0}) == cv::Point2d(1001, 4999));
  // The top-left corner itself is at OpenCV (-0.5, -0.5).
  CHECK(gt.Apply({-0.5, -0.5}) == cv::Point2d(1000, 5000));
  CHECK(gt.Apply({9.5, 9.5}) == cv::Point2d(1020, 4980));
  const cv::Point2d back = gt.Inverse({1001, 4999});
  CHECK(back.x == Approx(0.0).margin(1e-12));
  CHECK(back.y == Approx(0.0).margin(1e-12));
}

TEST_CASE("GeoTransform: rotated transforms invert exactly", "[georef]") {
  const GeoTransform gt = GeoTransform::FromGdal({500000, 0.3, 0.1, 5200000, 0.1, -0.3});
  for (const cv::Point2d& pixel :
       {cv::Point2d(0, 0), cv::Point2d(123.25, 4567.75), cv::Point2d(-10, 3)}) {
    const cv::Point2d back = gt.Inverse(gt.Apply(pixel));
    CHECK(back.x == Approx(pixel.x).margin(1e-6));
    CHECK(back.y == Approx(pixel.y).margin(1e-6));
  }
}

TEST_CASE("GeoTransform: a singular transform is rejected", "[georef]") {
  GLVL_CHECK_THROWS(GeoTransform::FromGdal({0, 1, 2, 0, 2, 4}), std::invalid_argument,
                    "not invertible");
  GLVL_CHECK_THROWS(GeoTransform::NorthUp(0, 1, 1, 0, 0, 5), std::invalid_argument,
                    "must be positive");
}

}  // namespace
}  // namespace glvl
