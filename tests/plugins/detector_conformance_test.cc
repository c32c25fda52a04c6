#include "libglvl/testing/detector_conformance.h"

#include "libglvl/util/strings.h"
#include "tests/plugins/plugin_test_util.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// Every registered detector, so that a plugin added to the registration below is checked too.
std::vector<std::string> RegisteredDetectors() {
  test::CreateDetector("sift");  // registers sift and orb
  return DetectorRegistry().Names();
}

TEST_CASE("Detector plugins pass the conformance checks", "[plugins]") {
  CHECK(RegisteredDetectors() == std::vector<std::string>{"orb", "sift"});
  const std::string name = GENERATE(from_range(RegisteredDetectors()));
  const std::unique_ptr<Detector> detector = test::CreateDetector(name);
  CHECK(detector->Name() == name);
  const std::vector<std::string> failures = CheckDetectorConformance(*detector);
  INFO(Join(failures, "\n"));
  CHECK(failures.empty());
}

TEST_CASE("Detector plugins pass the conformance checks with non-default options", "[plugins]") {
  // A small max_features exercises the selection of the strongest.
  const auto [name, yaml] = GENERATE(table<std::string, std::string>({
      {"sift", "max_features: 30\nroot_sift: false\n"},
      {"orb", "max_features: 30\nlevels: 3\nscale_factor: 2\n"},
  }));
  const std::vector<std::string> failures =
      CheckDetectorConformance(*test::CreateDetector(name, yaml));
  INFO(Join(failures, "\n"));
  CHECK(failures.empty());
}

TEST_CASE("Detector plugins are registered with a description", "[plugins]") {
  test::CreateDetector("sift");
  CHECK(DetectorRegistry().Has("sift"));
  CHECK(DetectorRegistry().Has("orb"));
  CHECK(DetectorRegistry().Description("sift").find("SIFT") != std::string::npos);
  CHECK(DetectorRegistry().Description("orb").find("ORB") != std::string::npos);
  CHECK(test::CreateDetector("sift")->Norm() == DescriptorNorm::kL2);
  CHECK(test::CreateDetector("orb")->Norm() == DescriptorNorm::kHamming);
}

TEST_CASE("Detector plugins: max_features keeps the strongest, strongest first", "[plugins]") {
  const std::string name = GENERATE("sift", "orb");
  const cv::Mat image = MakeShapesImage(cv::Size(640, 480), 5);
  const Features few = test::CreateDetector(name, "max_features: 50\n")->Detect(image);
  const Features many = test::CreateDetector(name, "max_features: 4000\n")->Detect(image);
  REQUIRE(many.size() > 50);
  CHECK(few.size() == 50);
  for (std::size_t i = 1; i < few.size(); ++i) {
    CHECK(few.keypoints[i - 1].response >= few.keypoints[i].response);
  }
  if (name == "sift") {
    // SIFT ranks all its features by contrast: the 50 are the first 50 of the full set. (ORB
    // spreads its budget over pyramid levels, so its 50 are not a prefix.)
    for (int i = 0; i < 50; ++i) {
      CHECK(few.keypoints[i].pt == many.keypoints[i].pt);
      CHECK(cv::norm(few.descriptors.row(i), many.descriptors.row(i), cv::NORM_INF) == 0);
    }
  }
}

TEST_CASE("Detector plugins: a mask keeps the budget for the region it keeps", "[plugins]") {
  const std::string name = GENERATE("sift", "orb");
  const cv::Mat image = MakeShapesImage(cv::Size(640, 480), 6);
  cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
  mask.colRange(0, 320).setTo(255);
  const std::unique_ptr<Detector> detector = test::CreateDetector(name, "max_features: 200\n");
  const Features masked = detector->Detect(image, mask);
  const Features left = test::CreateDetector(name)->Detect(image, mask);
  REQUIRE(left.size() > 200);  // the left half alone has more than 200 features
  CHECK(masked.size() == 200);
  for (const cv::KeyPoint& keypoint : masked.keypoints) CHECK(KeypointPixel(keypoint).x < 320);
}

TEST_CASE("Detector plugins give the same features when called from several threads", "[plugins]") {
  const std::string name = GENERATE("sift", "orb");
  const std::vector<std::string> failures =
      CheckConcurrentDetection(*test::CreateDetector(name), cv::Size(320, 240));
  for (const std::string& failure : failures) UNSCOPED_INFO(failure);
  CHECK(failures.empty());
}

}  // namespace
}  // namespace glvl
