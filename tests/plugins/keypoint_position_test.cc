// Keypoint positions without a bias in the image's own axes.
//
// A bias that every image shares would cancel between a frame and the map if both were seen the
// same way up, but the frame is turned by the heading, so a bias of b pixels in each image's axes
// moves the fix by up to 2b pixels. Rotating an image by exactly 180 degrees sends the pixel (x, y)
// to (W - 1 - x, H - 1 - y); a keypoint found at p + b in the image is then found at
// (W - 1 - x + b, H - 1 - y + b) in the rotated copy, 2b away from where p + b goes.
#include <map>
#include <opencv2/core.hpp>

#include "libglvl/testing/detector_conformance.h"
#include "tests/plugins/plugin_test_util.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

struct Offset {
  cv::Point2d sum{0, 0};
  int count = 0;
  cv::Point2d Mean() const { return count ? sum * (1.0 / count) : cv::Point2d(0, 0); }
};

// Mean offset, per pyramid level (cv::KeyPoint::octave as the plugin reports it) and over all,
// between each keypoint of the rotated copy and the rotated position of its counterpart in the
// image (the nearest keypoint of the same level within 1 px, kept only when it is unambiguous).
std::map<int, Offset> RotationOffsets(const Detector& detector, const cv::Mat& image) {
  cv::Mat rotated;
  cv::rotate(image, rotated, cv::ROTATE_180);
  const Features original = detector.Detect(image);
  const Features turned = detector.Detect(rotated);
  std::map<int, Offset> offsets;
  for (const cv::KeyPoint& p : original.keypoints) {
    const cv::Point2d expected(image.cols - 1 - p.pt.x, image.rows - 1 - p.pt.y);
    int found = 0;
    cv::Point2d offset;
    for (const cv::KeyPoint& q : turned.keypoints) {
      if (q.octave != p.octave) continue;
      const cv::Point2d d(q.pt.x - expected.x, q.pt.y - expected.y);
      if (std::hypot(d.x, d.y) < 1.0) {
        ++found;
        offset = d;
      }
    }
    if (found != 1) continue;
    for (int level : {p.octave, -1000}) {
      offsets[level].sum += offset;
      ++offsets[level].count;
    }
  }
  return offsets;
}

TEST_CASE("Detector plugins: keypoints have no bias in the image axes", "[plugins]") {
  const std::string name = GENERATE("sift", "orb");
  CAPTURE(name);
  const std::unique_ptr<Detector> detector = test::CreateDetector(name);
  const cv::Mat image = MakeShapesImage(cv::Size(640, 480), 5);
  const std::map<int, Offset> offsets = RotationOffsets(*detector, image);
  REQUIRE(offsets.count(-1000));
  const Offset& all = offsets.at(-1000);
  CAPTURE(all.count, all.Mean().x, all.Mean().y);
  REQUIRE(all.count >= 50);
  // Twice the bias: an uncorrected OpenCV SIFT gives 0.5 px, ORB 0.2-0.7 px on its coarser levels.
  CHECK(std::abs(all.Mean().x) < 0.1);
  CHECK(std::abs(all.Mean().y) < 0.1);
  for (const auto& [level, offset] : offsets) {
    if (level == -1000 || offset.count < 20) continue;
    CAPTURE(level, offset.count, offset.Mean().x, offset.Mean().y);
    CHECK(std::abs(offset.Mean().x) < 0.15);
    CHECK(std::abs(offset.Mean().y) < 0.15);
  }
}

}  // namespace
}  // namespace glvl
