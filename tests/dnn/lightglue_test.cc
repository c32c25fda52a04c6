#include "plugins/dnn/lightglue.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <utility>

#include "plugins/dnn/dnn.h"
#include "plugins/dnn/dnn_postprocess.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

std::string Sidecar() { return test::SourcePath("plugins/dnn/models/xfeat_lighterglue.yaml"); }

std::unique_ptr<Matcher> CreateMatcher(const std::string& yaml) {
  RegisterDnnPlugin(nullptr, nullptr, &MatcherRegistry());
  Config block = Config::Parse("name: lightglue\n" + yaml, "run.yaml");
  return MatcherRegistry().Create(block);
}

// The features of view `i` of the reference file: XFeat's keypoints and descriptors as PyTorch
// computed them, and the extent of the image they came from.
Features ReferenceFeatures(const cv::FileStorage& reference, int i) {
  cv::Mat keypoints, extent;
  Features features;
  reference["keypoints" + std::to_string(i)] >> keypoints;
  reference["descriptors" + std::to_string(i)] >> features.descriptors;
  reference["extent" + std::to_string(i)] >> extent;
  REQUIRE(keypoints.cols == 2);
  REQUIRE(features.descriptors.rows == keypoints.rows);
  REQUIRE(extent.total() == 4);
  for (int r = 0; r < keypoints.rows; ++r) {
    features.keypoints.emplace_back(keypoints.at<float>(r, 0), keypoints.at<float>(r, 1), 8.0f);
  }
  features.extent = cv::Rect2d(extent.at<double>(0), extent.at<double>(1), extent.at<double>(2),
                               extent.at<double>(3));
  return features;
}

std::set<std::pair<int, int>> Pairs(const std::vector<cv::DMatch>& matches) {
  std::set<std::pair<int, int>> pairs;
  for (const cv::DMatch& m : matches) pairs.insert({m.queryIdx, m.trainIdx});
  return pairs;
}

TEST_CASE("LightGlue: C++ outputs and matches equal the PyTorch reference", "[dnn]") {
  const std::string path = test::SourcePath("tests/dnn/data/xfeat_lighterglue_reference.yml.gz");
  cv::FileStorage reference(path, cv::FileStorage::READ);
  REQUIRE(reference.isOpened());
  const double tolerance = static_cast<double>(reference["tolerance"]);
  const double min_confidence = static_cast<double>(reference["min_confidence"]);
  REQUIRE(tolerance > 0);
  const Features f0 = ReferenceFeatures(reference, 0), f1 = ReferenceFeatures(reference, 1);
  const LightGlueModel model(Sidecar());
  CHECK(model.spec().descriptor_dim == 64);
  const LightGlueOutputs outputs =
      model.Run(NormalizedKeypoints(f0, static_cast<int>(f0.size())),
                NormalizedKeypoints(f1, static_cast<int>(f1.size())), f0.descriptors,
                f1.descriptors);
  cv::Mat sim, z0, z1, matches;
  reference["sim"] >> sim;
  reference["z0"] >> z0;
  reference["z1"] >> z1;
  reference["matches"] >> matches;
  REQUIRE(outputs.sim.size() == sim.size());
  REQUIRE(outputs.z0.size() == z0.size());
  REQUIRE(outputs.z1.size() == z1.size());
  CHECK(cv::norm(outputs.sim, sim, cv::NORM_INF) <= tolerance);
  CHECK(cv::norm(outputs.z0, z0, cv::NORM_INF) <= tolerance);
  CHECK(cv::norm(outputs.z1, z1, cv::NORM_INF) <= tolerance);

  // The C++ assignment of PyTorch's own scores gives PyTorch's matches exactly (the same pairs,
  // confidences to float rounding); of the C++ scores, nearly the same ones (a confidence near
  // the threshold may cross it).
  REQUIRE(matches.cols == 3);
  REQUIRE(matches.rows > 50);
  std::set<std::pair<int, int>> expected;
  for (int r = 0; r < matches.rows; ++r) {
    expected.insert({cvRound(matches.at<float>(r, 0)), cvRound(matches.at<float>(r, 1))});
  }
  const std::vector<cv::DMatch> same_scores = LightGlueAssign(sim, z0, z1, min_confidence);
  CHECK(Pairs(same_scores) == expected);
  for (const cv::DMatch& m : same_scores) {
    for (int r = 0; r < matches.rows; ++r) {
      if (cvRound(matches.at<float>(r, 0)) == m.queryIdx) {
        CHECK(std::abs(1 - m.distance - matches.at<float>(r, 2)) < 1e-4);
      }
    }
  }
  const std::set<std::pair<int, int>> got =
      Pairs(LightGlueAssign(outputs.sim, outputs.z0, outputs.z1, min_confidence));
  int common = 0;
  for (const auto& pair : got) common += static_cast<int>(expected.count(pair));
  CAPTURE(got.size(), expected.size(), common);
  CHECK(common >= 0.97 * expected.size());
  CHECK(got.size() <= expected.size() + 0.03 * expected.size());

  // The registered matcher runs the same steps.
  const std::unique_ptr<Matcher> matcher = CreateMatcher("");
  CHECK(matcher->Name() == "lightglue");
  CHECK(Pairs(matcher->Match(f0, f1)) == got);
}

TEST_CASE("LightGlueAssign: the mutual best pairs above the threshold", "[dnn]") {
  // Three by four: rows 0 and 1 prefer columns 1 and 2, which prefer them back; row 2 prefers
  // column 2 too, which keeps row 1; column 3 is unmatchable (z1 very negative).
  cv::Mat sim = (cv::Mat_<float>(3, 4) << 0, 8, 0, 0,  //
                 0, 0, 8, 0,                            //
                 0, 0, 6, 0);
  cv::Mat z0 = (cv::Mat_<float>(3, 1) << 20, 20, 20);
  cv::Mat z1 = (cv::Mat_<float>(4, 1) << 20, 20, 20, -20);
  const std::vector<cv::DMatch> matches = LightGlueAssign(sim, z0, z1, 0.1);
  REQUIRE(matches.size() == 2);
  // Row 0: softmax over its row e^8 / (3 + e^8); over column 1: e^8 / (2 + e^8).
  const double e8 = std::exp(8.0);
  const double p0 = e8 / (3 + e8) * e8 / (2 + e8);
  CHECK(matches[0].queryIdx == 0);
  CHECK(matches[0].trainIdx == 1);
  CHECK(1 - matches[0].distance == Approx(p0).epsilon(1e-5));
  CHECK(matches[1].queryIdx == 1);
  CHECK(matches[1].trainIdx == 2);
  CHECK(matches[1].distance > matches[0].distance);  // column 2 is shared with row 2
  // The threshold removes what is not confident enough; a low matchability does too.
  CHECK(LightGlueAssign(sim, z0, z1, 0.999).empty());
  z0.at<float>(0) = -20;
  CHECK(LightGlueAssign(sim, z0, z1, 0.1).size() == 1);
  CHECK(LightGlueAssign(cv::Mat(0, 4, CV_32F), cv::Mat(0, 1, CV_32F), z1, 0.1).empty());
  CHECK_THROWS_WITH(LightGlueAssign(sim, z1, z1, 0.1),
                    Catch::Contains("expected sim N0 x N1, z0 N0 x 1"));
}

TEST_CASE("NormalizedKeypoints: centre of the extent to 0, half its longer side to 1", "[dnn]") {
  Features features;
  features.keypoints = {cv::KeyPoint(-0.5f, -0.5f, 1), cv::KeyPoint(99.5f, 49.5f, 1),
                        cv::KeyPoint(49.5f, 24.5f, 1)};
  features.extent = cv::Rect2d(-0.5, -0.5, 100, 50);
  const cv::Mat n = NormalizedKeypoints(features, 3);
  REQUIRE(n.size() == cv::Size(2, 3));
  CHECK(n.at<float>(0, 0) == Approx(-1));
  CHECK(n.at<float>(0, 1) == Approx(-0.5));
  CHECK(n.at<float>(1, 0) == Approx(1));
  CHECK(n.at<float>(1, 1) == Approx(0.5));
  CHECK(n.at<float>(2, 0) == Approx(0).margin(1e-6));
  CHECK(NormalizedKeypoints(features, 1).rows == 1);
  // Without an extent: the keypoints' bounding box, a pixel wider.
  features.extent = cv::Rect2d();
  const cv::Mat box = NormalizedKeypoints(features, 2);
  CHECK(box.at<float>(0, 0) == Approx(-100.0 / 101));
  CHECK(box.at<float>(1, 0) == Approx(100.0 / 101));
  CHECK_THROWS_AS(NormalizedKeypoints(features, 4), std::invalid_argument);
}

TEST_CASE("LightGlue matcher: options, pairing and empty input", "[dnn]") {
  const std::string path = test::SourcePath("tests/dnn/data/xfeat_lighterglue_reference.yml.gz");
  cv::FileStorage reference(path, cv::FileStorage::READ);
  const Features f0 = ReferenceFeatures(reference, 0), f1 = ReferenceFeatures(reference, 1);

  // max_keypoints: only the strongest (first) keypoints take part.
  const std::vector<cv::DMatch> few = CreateMatcher("max_keypoints: 100\n")->Match(f0, f1);
  REQUIRE(!few.empty());
  for (const cv::DMatch& m : few) {
    CHECK(m.queryIdx < 100);
    CHECK(m.trainIdx < 100);
  }
  // A higher threshold keeps a subset.
  const auto all = Pairs(CreateMatcher("")->Match(f0, f1));
  const auto strict = Pairs(CreateMatcher("min_confidence: 0.9\n")->Match(f0, f1));
  CHECK(strict.size() < all.size());
  for (const auto& pair : strict) CHECK(all.count(pair) == 1);
  // Empty input gives no matches.
  Features none;
  none.descriptors.create(0, 64, CV_32F);
  CHECK(CreateMatcher("")->Match(none, f1).empty());
  CHECK(CreateMatcher("")->Match(f0, none).empty());

  CHECK_THROWS_WITH(CreateMatcher("max_keypoints: 0\n"),
                    Catch::Contains("max_keypoints = 0, must be > 0"));
  CHECK_THROWS_WITH(CreateMatcher("ratio: 0.8\n"), Catch::Contains("unknown key 'ratio'"));
  CHECK_THROWS_WITH(CreateMatcher("min_confidence: 1\n"),
                    Catch::Contains("min_confidence = 1, must be < 1"));
  CHECK_THROWS_WITH(CreateMatcher("model: xfeat\n"),
                    Catch::Contains("xfeat.yaml: kind") && Catch::Contains("not a matcher model"));
  // A matcher model is not a detector model, and the descriptors must be the model's.
  RegisterDnnPlugin(&DetectorRegistry(), nullptr);
  Config detector = Config::Parse("name: dnn\nmodel: xfeat_lighterglue\n", "run.yaml");
  CHECK_THROWS_WITH(DetectorRegistry().Create(detector),
                    Catch::Contains("not a feature model"));
  Features sift = f1;
  sift.descriptors = cv::Mat::ones(static_cast<int>(f1.size()), 128, CV_32F);
  CHECK_THROWS_WITH(CreateMatcher("")->Match(f0, sift),
                    Catch::Contains("64-dimensional float (L2) descriptor per keypoint") &&
                        Catch::Contains("got 300 x 128 L2"));
}

}  // namespace
}  // namespace glvl
