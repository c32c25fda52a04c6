#include "plugins/orb/orb.h"

#include <stdexcept>

#include "libglvl/testing/detector_conformance.h"
#include "tests/plugins/plugin_test_util.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("OrbOptions: FromConfig reads every field and writes back defaults", "[plugins]") {
  Config block = Config::Parse(R"(
name: orb
max_features: 800
scale_factor: 1.5
levels: 5
fast_threshold: 12
edge_threshold: 19
)",
                               "run.yaml");
  const OrbOptions options = OrbOptions::FromConfig(block);
  CHECK(options.max_features == 800);
  CHECK(options.scale_factor == 1.5);
  CHECK(options.levels == 5);
  CHECK(options.fast_threshold == 12);
  CHECK(options.edge_threshold == 19);
  CHECK(options.patch_size == 31);
  CHECK(block.Require<int>("patch_size") == 31);  // the resolved config holds the default
}

TEST_CASE("OrbOptions: an unknown key is rejected with the known keys", "[plugins]") {
  Config block =
      Config::Parse("detector:\n  name: orb\n  nlevels: 4\n", "run.yaml").Block("detector");
  GLVL_CHECK_THROWS(OrbOptions::FromConfig(block), std::invalid_argument,
                    "run.yaml: detector: unknown key 'nlevels'; known keys: edge_threshold, "
                    "fast_threshold, levels, max_features, name, patch_size, scale_factor");
  GLVL_CHECK_THROWS(test::CreateDetector("orb", "wta_k: 3\n"), std::invalid_argument,
                    "unknown key 'wta_k'");
}

TEST_CASE("OrbOptions: invalid values are rejected with the IsValid message", "[plugins]") {
  const auto [yaml, message] = GENERATE(table<std::string, std::string>({
      {"max_features: -1", "OrbOptions.max_features = -1, must be > 0"},
      {"scale_factor: 1", "OrbOptions.scale_factor = 1, must be > 1"},
      {"levels: 0", "OrbOptions.levels = 0, must be >= 1"},
      {"fast_threshold: 256", "OrbOptions.fast_threshold = 256, must be in [0, 255]"},
      {"fast_threshold: -1", "OrbOptions.fast_threshold = -1, must be in [0, 255]"},
      {"edge_threshold: -3", "OrbOptions.edge_threshold = -3, must be >= 0"},
      {"patch_size: 1", "OrbOptions.patch_size = 1, must be >= 2"},
  }));
  Config block = Config::Parse(yaml);
  GLVL_CHECK_THROWS(OrbOptions::FromConfig(block), std::invalid_argument, message);
  GLVL_CHECK_THROWS(test::CreateDetector("orb", yaml), std::invalid_argument, message);
  std::string error;
  CHECK(OrbOptions().IsValid(&error));
}

TEST_CASE("Orb: 32-byte binary descriptors, no keypoint within edge_threshold of the border",
          "[plugins]") {
  const int edge = GENERATE(31, 10);
  const cv::Mat image = MakeShapesImage(cv::Size(320, 240), 10);
  const Features features =
      test::CreateDetector("orb", GLVL_MESSAGE("edge_threshold: " << edge << "\n"))->Detect(image);
  REQUIRE(features.size() > 10);
  CHECK(features.norm == DescriptorNorm::kHamming);
  CHECK(features.descriptors.type() == CV_8UC1);
  CHECK(features.descriptors.cols == 32);
  for (const cv::KeyPoint& keypoint : features.keypoints) {
    CHECK(keypoint.pt.x >= edge - 1);
    CHECK(keypoint.pt.y >= edge - 1);
    CHECK(keypoint.pt.x <= image.cols - edge);
    CHECK(keypoint.pt.y <= image.rows - edge);
  }
}

TEST_CASE("Orb: a higher FAST threshold gives fewer features", "[plugins]") {
  const cv::Mat image = MakeShapesImage(cv::Size(320, 240), 11);
  const Features low = test::CreateDetector("orb", "fast_threshold: 5\n")->Detect(image);
  const Features high = test::CreateDetector("orb", "fast_threshold: 60\n")->Detect(image);
  CHECK(high.size() > 0);
  CHECK(high.size() < low.size());
}

}  // namespace
}  // namespace glvl
