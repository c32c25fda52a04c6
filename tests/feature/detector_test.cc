#include "libglvl/feature/detector.h"

#include <algorithm>
#include <opencv2/features2d.hpp>
#include <stdexcept>

#include "libglvl/testing/detector_conformance.h"
#include "libglvl/util/strings.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("CheckDetectorInput: accepts a gray image with or without a mask", "[feature]") {
  const cv::Mat image(30, 40, CV_8UC1, cv::Scalar(7));
  CHECK_NOTHROW(CheckDetectorInput(image, {}));
  CHECK_NOTHROW(CheckDetectorInput(image, cv::Mat(30, 40, CV_8UC1, cv::Scalar(0))));
  // A view into a larger image is a valid image too.
  const cv::Mat large(100, 100, CV_8UC1, cv::Scalar(1));
  CHECK_NOTHROW(CheckDetectorInput(large(cv::Rect(5, 5, 40, 30)), image));
}

TEST_CASE("CheckDetectorInput: rejects an empty, colour or non-8-bit image, naming its type",
          "[feature]") {
  GLVL_CHECK_THROWS(CheckDetectorInput(cv::Mat(), {}), std::invalid_argument,
                    "Detect: the image is empty");
  GLVL_CHECK_THROWS(CheckDetectorInput(cv::Mat(30, 40, CV_8UC3), {}), std::invalid_argument,
                    "expected an 8-bit single-channel image (CV_8UC1), got CV_8UC3 40x30");
  GLVL_CHECK_THROWS(CheckDetectorInput(cv::Mat(30, 40, CV_16UC1), {}), std::invalid_argument,
                    "got CV_16UC1 40x30");
  GLVL_CHECK_THROWS(CheckDetectorInput(cv::Mat(30, 40, CV_32FC1), {}), std::invalid_argument,
                    "got CV_32FC1 40x30");
}

TEST_CASE("CheckDetectorInput: rejects a mask of the wrong size or type", "[feature]") {
  const cv::Mat image(30, 40, CV_8UC1, cv::Scalar(7));
  GLVL_CHECK_THROWS(
      CheckDetectorInput(image, cv::Mat(30, 20, CV_8UC1)), std::invalid_argument,
      "the mask must be empty or CV_8UC1 of the image's size 40x30, got CV_8UC1 20x30");
  GLVL_CHECK_THROWS(CheckDetectorInput(image, cv::Mat(30, 40, CV_32FC1)), std::invalid_argument,
                    "got CV_32FC1 40x30");
  GLVL_CHECK_THROWS(CheckDetectorInput(image, cv::Mat(30, 40, CV_8UC3)), std::invalid_argument,
                    "got CV_8UC3 40x30");
}

TEST_CASE("KeypointPixel: OpenCV's convention, (0, 0) is the centre of the top-left pixel",
          "[feature]") {
  CHECK(KeypointPixel(cv::KeyPoint(0.f, 0.f, 1.f)) == cv::Point(0, 0));
  CHECK(KeypointPixel(cv::KeyPoint(-0.4f, 0.4f, 1.f)) == cv::Point(0, 0));
  CHECK(KeypointPixel(cv::KeyPoint(0.6f, 2.7f, 1.f)) == cv::Point(1, 3));
  CHECK(KeypointPixel(cv::KeyPoint(-0.6f, 0.f, 1.f)) == cv::Point(-1, 0));
}

// Keypoints 0..n-1 at distinct positions with response = `responses[i]`, and descriptor row i
// filled with the value i, so that the rows can be followed through FinishDetection().
void MakeRaw(const std::vector<float>& responses, std::vector<cv::KeyPoint>* keypoints,
             cv::Mat* descriptors) {
  keypoints->clear();
  *descriptors = cv::Mat(static_cast<int>(responses.size()), 4, CV_32F);
  for (int i = 0; i < static_cast<int>(responses.size()); ++i) {
    keypoints->emplace_back(cv::Point2f(2.f + i, 3.f), 5.f, -1.f, responses[i]);
    descriptors->row(i).setTo(i);
  }
}

TEST_CASE("FinishDetection: keeps the strongest, sorted, with their descriptor rows", "[feature]") {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  MakeRaw({0.1f, 0.9f, 0.5f, 0.7f, 0.3f}, &keypoints, &descriptors);
  const Features features =
      FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, cv::Size(20, 10), {}, 3);
  REQUIRE(features.size() == 3);
  CHECK(features.norm == DescriptorNorm::kL2);
  CHECK(features.keypoints[0].response == 0.9f);
  CHECK(features.keypoints[1].response == 0.7f);
  CHECK(features.keypoints[2].response == 0.5f);
  REQUIRE(features.descriptors.rows == 3);
  CHECK(features.descriptors.at<float>(0, 0) == 1);
  CHECK(features.descriptors.at<float>(1, 3) == 3);
  CHECK(features.descriptors.at<float>(2, 2) == 2);

  // 0 keeps all.
  CHECK(FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, cv::Size(20, 10), {}, 0)
            .size() == 5);
}

TEST_CASE("FinishDetection: the order does not depend on the input order", "[feature]") {
  // Equal responses are ordered by position, equal keypoints by descriptor.
  std::vector<cv::KeyPoint> keypoints = {
      cv::KeyPoint(5.f, 1.f, 3.f, -1.f, 0.5f), cv::KeyPoint(2.f, 1.f, 3.f, -1.f, 0.5f),
      cv::KeyPoint(9.f, 0.f, 3.f, -1.f, 0.5f), cv::KeyPoint(2.f, 1.f, 3.f, -1.f, 0.5f),
      cv::KeyPoint(1.f, 4.f, 3.f, -1.f, 0.8f)};
  cv::Mat descriptors = (cv::Mat_<uchar>(5, 2) << 1, 1, 7, 7, 3, 3, 2, 2, 4, 4);
  const Features reference =
      FinishDetection(keypoints, descriptors, DescriptorNorm::kHamming, cv::Size(20, 10), {}, 0);
  REQUIRE(reference.size() == 5);
  CHECK(reference.keypoints[0].pt == cv::Point2f(1, 4));  // strongest
  CHECK(reference.keypoints[1].pt == cv::Point2f(9, 0));  // then by y
  CHECK(reference.keypoints[2].pt == cv::Point2f(2, 1));  // then by x
  CHECK(reference.descriptors.at<uchar>(2, 0) == 2);      // equal keypoints: by descriptor
  CHECK(reference.descriptors.at<uchar>(3, 0) == 7);
  CHECK(reference.keypoints[4].pt == cv::Point2f(5, 1));

  std::vector<int> order = {0, 1, 2, 3, 4};
  while (std::next_permutation(order.begin(), order.end())) {
    std::vector<cv::KeyPoint> shuffled;
    cv::Mat shuffled_descriptors(5, 2, CV_8U);
    for (int i = 0; i < 5; ++i) {
      shuffled.push_back(keypoints[order[i]]);
      descriptors.row(order[i]).copyTo(shuffled_descriptors.row(i));
    }
    const Features features = FinishDetection(shuffled, shuffled_descriptors,
                                              DescriptorNorm::kHamming, cv::Size(20, 10), {}, 0);
    REQUIRE(features.size() == 5);
    for (int i = 0; i < 5; ++i) {
      CHECK(features.keypoints[i].pt == reference.keypoints[i].pt);
      CHECK(features.descriptors.at<uchar>(i, 0) == reference.descriptors.at<uchar>(i, 0));
    }
  }
}

TEST_CASE("FinishDetection: drops keypoints outside the image or where the mask is 0",
          "[feature]") {
  const cv::Size size(20, 10);
  std::vector<cv::KeyPoint> keypoints = {
      cv::KeyPoint(-0.4f, 5.f, 3.f, -1.f, 0.1f),   // pixel (0, 5): inside
      cv::KeyPoint(-0.6f, 5.f, 3.f, -1.f, 0.2f),   // pixel (-1, 5): outside
      cv::KeyPoint(19.4f, 9.4f, 3.f, -1.f, 0.3f),  // pixel (19, 9): inside
      cv::KeyPoint(19.6f, 5.f, 3.f, -1.f, 0.4f),   // pixel (20, 5): outside
      cv::KeyPoint(10.f, 2.f, 3.f, -1.f, 0.5f),    // masked out
      cv::KeyPoint(12.f, 2.f, 3.f, -1.f, 0.6f)};
  const cv::Mat descriptors(6, 3, CV_32F, cv::Scalar(1));
  cv::Mat mask(size, CV_8UC1, cv::Scalar(255));
  mask.at<uchar>(2, 10) = 0;

  const Features unmasked =
      FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, size, {}, 0);
  CHECK(unmasked.size() == 4);
  const Features masked =
      FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, size, mask, 0);
  REQUIRE(masked.size() == 3);
  CHECK(masked.keypoints[0].pt == cv::Point2f(12.f, 2.f));
  CHECK(masked.keypoints[1].pt == cv::Point2f(19.4f, 9.4f));
  CHECK(masked.keypoints[2].pt == cv::Point2f(-0.4f, 5.f));
  CHECK(masked.descriptors.rows == 3);
}

TEST_CASE("FinishDetection: no keypoints gives zero descriptor rows of the norm's type",
          "[feature]") {
  const Features l2 = FinishDetection({}, cv::Mat(), DescriptorNorm::kL2, cv::Size(8, 8), {}, 10);
  CHECK(l2.empty());
  CHECK(l2.descriptors.rows == 0);
  CHECK(l2.descriptors.type() == CV_32F);
  const Features binary =
      FinishDetection({}, cv::Mat(0, 32, CV_8U), DescriptorNorm::kHamming, cv::Size(8, 8), {}, 0);
  CHECK(binary.descriptors.rows == 0);
  CHECK(binary.descriptors.cols == 32);
  CHECK(binary.descriptors.type() == CV_8U);
  CHECK(binary.norm == DescriptorNorm::kHamming);
}

TEST_CASE("DetectorRegistry: one registry of kind 'detector'", "[feature]") {
  CHECK(&DetectorRegistry() == &DetectorRegistry());
  Config block =
      Config::Parse("detector:\n  name: no_such_detector\n", "run.yaml").Block("detector");
  GLVL_CHECK_THROWS(DetectorRegistry().Create(block), std::invalid_argument,
                    "run.yaml: detector.name: unknown detector 'no_such_detector'");
}

// A small detector to test the conformance checks themselves: FAST corners with a descriptor of
// the 3x3 neighbourhood. `flaw` breaks one rule on purpose.
enum class Flaw {
  kNone,
  kIgnoresMask,
  kNotDeterministic,
  kThrowsOnBlank,
  kNoInputCheck,
  kWrongDescriptorType,
  kOutsideImage,
  kFindsNothing
};

class FastDetector : public Detector {
 public:
  explicit FastDetector(Flaw flaw) : flaw_(flaw) {}

  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    if (flaw_ != Flaw::kNoInputCheck) CheckDetectorInput(image, mask);
    std::vector<cv::KeyPoint> keypoints;
    if (flaw_ != Flaw::kFindsNothing) cv::FAST(image, keypoints, 20);
    if (flaw_ == Flaw::kThrowsOnBlank && keypoints.empty()) throw std::runtime_error("nothing");
    cv::Mat padded;
    cv::copyMakeBorder(image, padded, 1, 1, 1, 1, cv::BORDER_REPLICATE);
    cv::Mat descriptors(static_cast<int>(keypoints.size()), 9, CV_32F);
    for (int i = 0; i < descriptors.rows; ++i) {
      const cv::Point pixel = KeypointPixel(keypoints[i]);
      cv::Mat patch = padded(cv::Rect(pixel.x, pixel.y, 3, 3)).clone().reshape(1, 1);
      patch.convertTo(descriptors.row(i), CV_32F);
    }
    if (flaw_ == Flaw::kNotDeterministic) {
      for (cv::KeyPoint& keypoint : keypoints) keypoint.response += 0.001f * (++calls_ % 7);
    }
    const cv::Mat kept_mask = flaw_ == Flaw::kIgnoresMask ? cv::Mat() : mask;
    Features features =
        FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, image.size(), kept_mask, 0);
    if (flaw_ == Flaw::kOutsideImage && !features.empty()) features.keypoints[0].pt.x += image.cols;
    if (flaw_ == Flaw::kWrongDescriptorType) {
      features.descriptors.convertTo(features.descriptors, CV_64F);
    }
    return features;
  }
  DescriptorNorm Norm() const override { return DescriptorNorm::kL2; }
  std::string Name() const override { return "fast"; }

 private:
  Flaw flaw_;
  mutable int calls_ = 0;
};

TEST_CASE("CheckDetectorConformance: a conforming detector passes", "[feature]") {
  const std::vector<std::string> failures = CheckDetectorConformance(FastDetector(Flaw::kNone));
  INFO(Join(failures, "\n"));
  CHECK(failures.empty());
}

TEST_CASE("CheckDetectorConformance: each broken rule is reported", "[feature]") {
  const auto [flaw, expected] = GENERATE(table<Flaw, std::string>({
      {Flaw::kIgnoresMask, "keypoints where the mask is 0"},
      {Flaw::kNotDeterministic, "not deterministic"},
      {Flaw::kThrowsOnBlank, "blank 320x240 image of value 0: Detect() threw: nothing"},
      {Flaw::kNoInputCheck, "3-channel image: threw"},
      {Flaw::kWrongDescriptorType, "descriptors are CV_64FC1, expected CV_32FC1"},
      {Flaw::kOutsideImage, "keypoints outside the image"},
      {Flaw::kFindsNothing, "found 0 keypoints; expected at least 10"},
  }));
  const std::vector<std::string> failures = CheckDetectorConformance(FastDetector(flaw));
  const std::string report = Join(failures, "\n");
  INFO(report);
  CHECK(report.find("fast: ") == 0);
  CHECK(report.find(expected) != std::string::npos);
}

}  // namespace
}  // namespace glvl
