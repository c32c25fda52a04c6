// Matching real detector output: both matchers with both plugins on an image and a copy of it
// under a known rotation, scale and shift.
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>
#include <utility>

#include "libglvl/feature/matcher.h"
#include "libglvl/testing/detector_conformance.h"
#include "tests/plugins/plugin_test_util.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

std::unique_ptr<Matcher> CreateMatcher(const std::string& name, const std::string& yaml = "") {
  RegisterBuiltinMatchers(&MatcherRegistry());
  Config block = Config::Parse("name: " + name + "\n" + yaml, "test.yaml");
  return MatcherRegistry().Create(block);
}

// An image and a copy warped by `warped_from_image`, a rotation by 12 degrees about the centre,
// scaled by 0.9 and shifted by (17, -9) pixels.
struct WarpedPair {
  cv::Mat image;
  cv::Mat warped;
  cv::Matx23d warped_from_image;
};

WarpedPair MakeWarpedPair() {
  WarpedPair pair;
  pair.image = MakeShapesImage(cv::Size(640, 480), 21);
  cv::Mat rotation = cv::getRotationMatrix2D(cv::Point2f(319.5f, 239.5f), 12, 0.9);
  rotation.at<double>(0, 2) += 17;
  rotation.at<double>(1, 2) += -9;
  pair.warped_from_image = cv::Matx23d(rotation);
  // Both images use OpenCV's convention, (0, 0) at the centre of the top-left pixel, as keypoints.
  cv::warpAffine(pair.image, pair.warped, rotation, pair.image.size(), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  return pair;
}

// The fraction of `matches` whose train keypoint lies within `tolerance` pixels of where the known
// transform puts its query keypoint.
double AgreeingFraction(const std::vector<cv::DMatch>& matches, const Features& query,
                        const Features& train, const cv::Matx23d& train_from_query,
                        double tolerance) {
  if (matches.empty()) return 0;
  int agreeing = 0;
  for (const cv::DMatch& match : matches) {
    const cv::Point2f& p = query.keypoints[match.queryIdx].pt;
    const cv::Vec2d expected = train_from_query * cv::Vec3d(p.x, p.y, 1);
    const cv::Point2f& q = train.keypoints[match.trainIdx].pt;
    agreeing += std::hypot(q.x - expected[0], q.y - expected[1]) <= tolerance;
  }
  return static_cast<double>(agreeing) / matches.size();
}

std::set<std::pair<int, int>> Pairs(const std::vector<cv::DMatch>& matches) {
  std::set<std::pair<int, int>> pairs;
  for (const cv::DMatch& match : matches) pairs.insert({match.queryIdx, match.trainIdx});
  return pairs;
}

TEST_CASE("Matching: most matches agree with a known rotation, scale and shift", "[plugins]") {
  const std::string detector_name = GENERATE("sift", "orb");
  const std::string matcher_name = GENERATE("bruteforce", "flann");
  CAPTURE(detector_name, matcher_name);
  const WarpedPair pair = MakeWarpedPair();
  const std::unique_ptr<Detector> detector = test::CreateDetector(detector_name);
  const Features query = detector->Detect(pair.image);
  const Features train = detector->Detect(pair.warped);
  const std::vector<cv::DMatch> matches = CreateMatcher(matcher_name)->Match(query, train);
  const double agreeing = AgreeingFraction(matches, query, train, pair.warped_from_image, 3.0);
  CAPTURE(query.size(), train.size(), matches.size(), agreeing);
  CHECK(matches.size() >= 100);
  CHECK(agreeing > 0.8);
}

TEST_CASE("Matching: the ratio test and the mutual check only remove matches", "[plugins]") {
  const std::string detector_name = GENERATE("sift", "orb");
  const std::string matcher_name = GENERATE("bruteforce", "flann");
  CAPTURE(detector_name, matcher_name);
  const WarpedPair pair = MakeWarpedPair();
  const std::unique_ptr<Detector> detector = test::CreateDetector(detector_name);
  const Features query = detector->Detect(pair.image);
  const Features train = detector->Detect(pair.warped);
  auto match = [&](const std::string& yaml) {
    return Pairs(CreateMatcher(matcher_name, yaml)->Match(query, train));
  };
  const auto none = match("ratio: 1\nmutual: false\n");
  const auto ratio = match("ratio: 0.8\nmutual: false\n");
  const auto mutual = match("ratio: 1\nmutual: true\n");
  const auto both = match("ratio: 0.8\nmutual: true\n");
  CAPTURE(none.size(), ratio.size(), mutual.size(), both.size());
  // Without tests every query feature gets its nearest neighbour.
  CHECK(none.size() >= query.size() * 9 / 10);
  auto subset = [](const auto& small, const auto& large) {
    return std::includes(large.begin(), large.end(), small.begin(), small.end());
  };
  CHECK(subset(ratio, none));
  CHECK(subset(mutual, none));
  CHECK(subset(both, ratio));
  CHECK(subset(both, mutual));
  // On this pair each test removes wrong matches.
  CHECK(ratio.size() < none.size());
  CHECK(mutual.size() < none.size());
}

TEST_CASE("Matching: the tests raise the share of correct matches", "[plugins]") {
  const std::string detector_name = GENERATE("sift", "orb");
  CAPTURE(detector_name);
  const WarpedPair pair = MakeWarpedPair();
  const std::unique_ptr<Detector> detector = test::CreateDetector(detector_name);
  const Features query = detector->Detect(pair.image);
  const Features train = detector->Detect(pair.warped);
  const auto plain = CreateMatcher("bruteforce", "ratio: 1\nmutual: false\n")->Match(query, train);
  const auto tested = CreateMatcher("bruteforce")->Match(query, train);
  const double plain_share = AgreeingFraction(plain, query, train, pair.warped_from_image, 3.0);
  const double tested_share = AgreeingFraction(tested, query, train, pair.warped_from_image, 3.0);
  CAPTURE(plain.size(), tested.size(), plain_share, tested_share);
  CHECK(tested_share > plain_share);
}

TEST_CASE("Matching: SIFT and ORB features cannot be matched together", "[plugins]") {
  const std::string matcher_name = GENERATE("bruteforce", "flann");
  const cv::Mat image = MakeShapesImage(cv::Size(320, 240), 22);
  const Features sift = test::CreateDetector("sift")->Detect(image);
  const Features orb = test::CreateDetector("orb")->Detect(image);
  REQUIRE(!sift.empty());
  REQUIRE(!orb.empty());
  const std::unique_ptr<Matcher> matcher = CreateMatcher(matcher_name);
  GLVL_CHECK_THROWS(matcher->Match(sift, orb), std::invalid_argument,
                    "the query features use the L2 norm but the train features use Hamming");
  GLVL_CHECK_THROWS(matcher->Match(orb, sift), std::invalid_argument,
                    "the query features use the Hamming norm but the train features use L2");
}

TEST_CASE("Matching: a blank image gives no features and no matches", "[plugins]") {
  const std::string detector_name = GENERATE("sift", "orb");
  const std::string matcher_name = GENERATE("bruteforce", "flann");
  const std::unique_ptr<Detector> detector = test::CreateDetector(detector_name);
  const Features blank = detector->Detect(cv::Mat(240, 320, CV_8UC1, cv::Scalar(90)));
  const Features textured = detector->Detect(MakeShapesImage(cv::Size(320, 240), 23));
  CHECK(blank.empty());
  const std::unique_ptr<Matcher> matcher = CreateMatcher(matcher_name);
  CHECK(matcher->Match(blank, textured).empty());
  CHECK(matcher->Match(textured, blank).empty());
}

}  // namespace
}  // namespace glvl
