#include "libglvl/retrieval/index_geometry.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("IndexGeometry: index and map pixels, known answers and round trips", "[retrieval]") {
  const IndexGeometry half(0.5);  // an index read twice as fine as the map
  const cv::Point2d p(12.25, 7.5);
  CHECK(cv::norm(half.MapFromIndex(half.IndexFromMap(p)) - p) < 1e-12);
  CHECK(half.IndexFromMap({0, 0}) == cv::Point2d(0.5, 0.5));  // map pixel 0 = index pixels 0, 1
  const cv::Matx33d m = half.MapFromIndexMatrix();
  const cv::Vec3d q = m * cv::Vec3d(p.x, p.y, 1);
  CHECK(cv::norm(cv::Point2d(q[0], q[1]) - half.MapFromIndex(p)) < 1e-12);
  // The inner window's pixels in a read of the window around it.
  CHECK(half.ReadSize({84, 84, 232, 232}) == cv::Size(464, 464));
  CHECK(half.ReadPixelsOf({100, 100, 200, 200}, {84, 84, 232, 232}) == cv::Rect(32, 32, 400, 400));
  const IndexGeometry twice(2.0);
  CHECK(twice.ReadPixelsOf({100, 100, 200, 200}, {84, 84, 232, 232}) == cv::Rect(8, 8, 100, 100));
  // Read pixel 0 of a window from (10, 20) at 2 map pixels per read pixel covers map pixels 10
  // and 11: its centre is map x 10.5.
  std::vector<cv::KeyPoint> keypoints = {cv::KeyPoint(0, 0, 4)};
  twice.ToMapPixels({10, 20, 100, 100}, &keypoints);
  CHECK(keypoints[0].pt == cv::Point2f(10.5f, 20.5f));
  CHECK(keypoints[0].size == 8);
  CHECK_THROWS_AS(IndexGeometry(0), std::invalid_argument);
}

}  // namespace
}  // namespace glvl
