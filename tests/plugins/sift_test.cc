#include "plugins/sift/sift.h"

#include <cmath>
#include <stdexcept>

#include "libglvl/testing/detector_conformance.h"
#include "tests/plugins/plugin_test_util.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("SiftOptions: FromConfig reads every field and writes back defaults", "[plugins]") {
  Config block = Config::Parse(R"(
name: sift
max_features: 1500
octave_layers: 4
contrast_threshold: 0.02
edge_threshold: 12
sigma: 1.2
)",
                               "run.yaml");
  const SiftOptions options = SiftOptions::FromConfig(block);
  CHECK(options.max_features == 1500);
  CHECK(options.octave_layers == 4);
  CHECK(options.contrast_threshold == 0.02);
  CHECK(options.edge_threshold == 12);
  CHECK(options.sigma == 1.2);
  CHECK(options.root_sift == true);
  CHECK(block.Require<bool>("root_sift") == true);  // the resolved config holds the default
  Config plain = Config::Parse("root_sift: false\n");
  CHECK(SiftOptions::FromConfig(plain).root_sift == false);
  CHECK(plain.Require<int>("max_features") == 4000);
}

TEST_CASE("SiftOptions: an unknown key is rejected with the known keys", "[plugins]") {
  Config block =
      Config::Parse("detector:\n  name: sift\n  max_feature: 10\n", "run.yaml").Block("detector");
  GLVL_CHECK_THROWS(
      SiftOptions::FromConfig(block), std::invalid_argument,
      "run.yaml: detector: unknown key 'max_feature'; known keys: contrast_threshold, "
      "edge_threshold, max_features, name, octave_layers, root_sift, sigma");
  // Through the registry too.
  GLVL_CHECK_THROWS(test::CreateDetector("sift", "sgima: 1\n"), std::invalid_argument,
                    "unknown key 'sgima'");
}

TEST_CASE("SiftOptions: invalid values are rejected with the IsValid message", "[plugins]") {
  const auto [yaml, message] = GENERATE(table<std::string, std::string>({
      {"max_features: -1", "SiftOptions.max_features = -1, must be > 0"},
      {"max_features: 0", "SiftOptions.max_features = 0, must be > 0"},
      {"octave_layers: 0", "SiftOptions.octave_layers = 0, must be >= 1"},
      {"contrast_threshold: -0.1", "SiftOptions.contrast_threshold = -0.1, must be >= 0"},
      {"edge_threshold: 0", "SiftOptions.edge_threshold = 0, must be > 0"},
      {"sigma: -1", "SiftOptions.sigma = -1, must be > 0"},
  }));
  Config block = Config::Parse(yaml);
  GLVL_CHECK_THROWS(SiftOptions::FromConfig(block), std::invalid_argument, message);
  GLVL_CHECK_THROWS(test::CreateDetector("sift", yaml), std::invalid_argument, message);
  std::string error;
  CHECK(SiftOptions().IsValid(&error));
}

TEST_CASE("SiftOptions: IsValid rejects NaN", "[plugins]") {
  SiftOptions options;
  options.sigma = std::nan("");
  std::string error;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error == "SiftOptions.sigma = nan, must be > 0");
}

TEST_CASE("Sift: RootSIFT descriptors are non-negative with unit L2 norm", "[plugins]") {
  const cv::Mat image = MakeShapesImage(cv::Size(320, 240), 8);
  const Features root = test::CreateDetector("sift")->Detect(image);
  const Features plain = test::CreateDetector("sift", "root_sift: false\n")->Detect(image);
  REQUIRE(root.size() > 10);
  REQUIRE(root.size() == plain.size());
  CHECK(root.descriptors.cols == 128);
  for (int row = 0; row < root.descriptors.rows; ++row) {
    CHECK(cv::norm(root.descriptors.row(row), cv::NORM_L2) == Approx(1.0).epsilon(1e-4));
    double min_value = 0;
    cv::minMaxLoc(root.descriptors.row(row), &min_value);
    CHECK(min_value >= 0);
    // RootSIFT is the square root of the L1-normalised SIFT descriptor.
    cv::Mat expected;
    cv::sqrt(plain.descriptors.row(row) / cv::norm(plain.descriptors.row(row), cv::NORM_L1),
             expected);
    CHECK(cv::norm(root.descriptors.row(row), expected, cv::NORM_INF) < 1e-5);
  }
  // OpenCV's own descriptors are scaled to a norm of 512.
  CHECK(cv::norm(plain.descriptors.row(0), cv::NORM_L2) == Approx(512).epsilon(0.01));
}

TEST_CASE("Sift: a higher contrast threshold gives fewer features", "[plugins]") {
  const cv::Mat image = MakeShapesImage(cv::Size(320, 240), 9);
  const Features low = test::CreateDetector("sift", "contrast_threshold: 0.02\n")->Detect(image);
  const Features high = test::CreateDetector("sift", "contrast_threshold: 0.12\n")->Detect(image);
  CHECK(high.size() > 0);
  CHECK(high.size() < low.size());
}

}  // namespace
}  // namespace glvl
