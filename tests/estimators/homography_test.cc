#include "libglvl/estimators/homography.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "tests/estimators/synthetic_views.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

using test::MakeCorrespondences;
using test::TrueMapFromFrame;

TEST_CASE("EstimateHomography: recovers a tilted, rotated, scaled view from 40% outliers",
          "[estimators]") {
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const test::Correspondences data = MakeCorrespondences(300, 0.4, 1.0, 7);
  RansacOptions options;
  options.method = method;
  const HomographyReport report = EstimateHomography(data.source, data.target, options);
  REQUIRE(report.success);
  CHECK(report.reason.empty());
  CHECK(report.target_from_source(2, 2) == 1.0);
  CHECK(test::MaxGridError(report.target_from_source, TrueMapFromFrame()) < 1.0);

  REQUIRE(report.inlier_mask.size() == data.source.size());
  int true_inliers = 0;
  int found_true_inliers = 0;
  int found_outliers = 0;
  int marked = 0;
  for (std::size_t i = 0; i < data.source.size(); ++i) {
    true_inliers += data.is_inlier[i];
    marked += report.inlier_mask[i] != 0;
    if (report.inlier_mask[i]) (data.is_inlier[i] ? found_true_inliers : found_outliers)++;
  }
  CHECK(report.num_inliers == marked);
  // With 1 px noise per coordinate, 1.1% of true inliers lie beyond the 3 px threshold.
  CHECK(found_true_inliers >= 0.96 * true_inliers);
  CHECK(found_outliers <= 2);
}

TEST_CASE("EstimateHomography: too few correspondences or inliers fail with a reason",
          "[estimators]") {
  test::Correspondences data = MakeCorrespondences(7, 0.0, 1.0, 1);
  HomographyReport report = EstimateHomography(data.source, data.target, {});
  CHECK_FALSE(report.success);
  CHECK(report.reason == "only 7 correspondences, need at least 10");
  CHECK(report.num_inliers == 0);
  CHECK(report.inlier_mask == std::vector<char>(7, 0));

  // 30 true inliers among 300 are found, but fewer than the 50 asked for.
  data = MakeCorrespondences(300, 0.9, 1.0, 2);
  RansacOptions options;
  options.min_inliers = 50;
  report = EstimateHomography(data.source, data.target, options);
  CHECK_FALSE(report.success);
  CHECK_THAT(report.reason, Catch::Matches("[0-9]+ inliers of 300 after MAGSAC\\+\\+, need at "
                                           "least 50"));
  CHECK(report.num_inliers < 50);
}

TEST_CASE("EstimateHomography: pure outliers fail with a reason, not an exception",
          "[estimators]") {
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const test::Correspondences data = MakeCorrespondences(300, 1.0, 1.0, 3);
  RansacOptions options;
  options.method = method;
  HomographyReport report;
  REQUIRE_NOTHROW(report = EstimateHomography(data.source, data.target, options));
  CHECK_FALSE(report.success);
  CHECK_FALSE(report.reason.empty());
  CAPTURE(report.reason);
  CHECK(report.inlier_mask.size() == 300);
}

TEST_CASE("EstimateHomography: the same inputs and seed give the same result", "[estimators]") {
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const test::Correspondences data = MakeCorrespondences(300, 0.5, 1.0, 4);
  RansacOptions options;
  options.method = method;
  options.seed = 1234;
  const HomographyReport first = EstimateHomography(data.source, data.target, options);
  const HomographyReport second = EstimateHomography(data.source, data.target, options);
  REQUIRE(first.success);
  for (int i = 0; i < 9; ++i)
    CHECK(first.target_from_source.val[i] == second.target_from_source.val[i]);
  CHECK(first.inlier_mask == second.inlier_mask);
  CHECK(first.num_inliers == second.num_inliers);
}

TEST_CASE("EstimateHomography: a mirrored view is rejected", "[estimators]") {
  // The frame flipped left to right before the true mapping: clean, but never a camera view.
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const cv::Matx33d mirror(-1, 0, test::kFrameWidth, 0, 1, 0, 0, 0, 1);
  const test::Correspondences data =
      MakeCorrespondences(200, 0.0, 0.5, 5, TrueMapFromFrame() * mirror);
  RansacOptions options;
  options.method = method;
  const HomographyReport report = EstimateHomography(data.source, data.target, options);
  CHECK_FALSE(report.success);
  CAPTURE(report.reason);
  if (method == RansacMethod::kRansac) {
    // Classic RANSAC fits the mirrored model; glvl rejects it and keeps it for diagnostics.
    CHECK_THAT(report.reason, Catch::Contains("mirrors the image"));
    CHECK(report.num_inliers > 150);
  } else {
    // USAC's sample check already discards orientation-flipping samples.
    CHECK_THAT(report.reason, Catch::Contains("found no homography"));
  }
}

TEST_CASE("EstimateHomography: a tilted view far from the map origin is accepted", "[estimators]") {
  // Far from the origin the upper-left 2x2 block of H is not its local Jacobian: it carries the
  // translation times the perspective row, and here its determinant is negative although the view
  // is not mirrored (the Jacobian at every frame pixel is orientation-preserving).
  const cv::Matx33d centre(1, 0, -test::kFrameWidth / 2, 0, 1, -test::kFrameHeight / 2, 0, 0, 1);
  const cv::Matx33d tilt(1, 0, 0, 0, 1, 0, -1.5e-4, -1e-4, 1);
  cv::Matx33d truth = test::ClockwiseSimilarity(35, 0.3, 9000, 7000) * tilt * centre;
  truth *= 1.0 / truth(2, 2);
  REQUIRE(truth(0, 0) * truth(1, 1) - truth(0, 1) * truth(1, 0) < 0);
  REQUIRE(cv::determinant(HomographyJacobian(truth, {0, 0})) > 0);
  REQUIRE(cv::determinant(HomographyJacobian(truth, {test::kFrameWidth, test::kFrameHeight})) > 0);
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const test::Correspondences data = MakeCorrespondences(200, 0.3, 0.5, 8, truth);
  RansacOptions options;
  options.method = method;
  const HomographyReport report = EstimateHomography(data.source, data.target, options);
  CAPTURE(report.reason);
  REQUIRE(report.success);
  const cv::Point2d centre_pixel(test::kFrameWidth / 2, test::kFrameHeight / 2);
  CHECK(cv::norm(ApplyHomography(report.target_from_source, centre_pixel) -
                 ApplyHomography(truth, centre_pixel)) < 1.0);
}

TEST_CASE("EstimateHomography: a view collapsed onto a line is rejected", "[estimators]") {
  // Targets on a line: any model that fits them is singular.
  const cv::Matx33d collapse(0.3, 0.1, 2000, 0.15, 0.05, 1500, 0, 0, 1);
  const test::Correspondences data = MakeCorrespondences(200, 0.0, 0.0, 6, collapse);
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  RansacOptions options;
  options.method = method;
  HomographyReport report;
  REQUIRE_NOTHROW(report = EstimateHomography(data.source, data.target, options));
  CHECK_FALSE(report.success);
  CAPTURE(report.reason);
  CHECK_FALSE(report.reason.empty());
}

TEST_CASE("EstimateHomography: mismatched sizes and non-finite points throw", "[estimators]") {
  const test::Correspondences data = MakeCorrespondences(20, 0.0, 1.0, 7);
  std::vector<cv::Point2d> shorter(data.target.begin(), data.target.end() - 1);
  GLVL_CHECK_THROWS(EstimateHomography(data.source, shorter, {}), std::invalid_argument,
                    "20 source points but 19 target points");
  std::vector<cv::Point2d> bad = data.target;
  bad[3].y = std::nan("");
  GLVL_CHECK_THROWS(EstimateHomography(data.source, bad, {}), std::invalid_argument,
                    "correspondence 3 is not finite");
  RansacOptions options;
  options.threshold_px = 0;
  GLVL_CHECK_THROWS(EstimateHomography(data.source, data.target, options), std::invalid_argument,
                    "RansacOptions.threshold_px = 0");
}

TEST_CASE("RansacOptions: IsValid names the field at fault", "[estimators]") {
  std::string error;
  CHECK(RansacOptions().IsValid(&error));
  CHECK(RansacOptions().IsValid(nullptr));
  RansacOptions options;
  options.threshold_px = -1;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error == "RansacOptions.threshold_px = -1, must be a finite number > 0");
  options = {};
  options.confidence = 1;
  CHECK_FALSE(options.IsValid(&error));
  CHECK_THAT(error, Catch::StartsWith("RansacOptions.confidence = 1, must be in (0, 1)"));
  options = {};
  options.max_iterations = 0;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error == "RansacOptions.max_iterations = 0, must be > 0");
  options = {};
  options.min_inliers = 3;
  CHECK_FALSE(options.IsValid(&error));
  CHECK_THAT(error, Catch::StartsWith("RansacOptions.min_inliers = 3, must be >= 4"));
  CHECK_FALSE(options.IsValid(nullptr));
}

TEST_CASE("RansacOptions: FromConfig reads fields, writes defaults back, names the key at fault",
          "[estimators]") {
  Config config =
      Config::Parse("ransac:\n  method: usac\n  threshold_px: 2.5\n  seed: 9\n", "run.yaml");
  Config block = config.Block("ransac");
  const RansacOptions options = RansacOptions::FromConfig(block);
  CHECK(options.method == RansacMethod::kUsac);
  CHECK(block.Require<std::string>("method") == "usac");
  CHECK(options.threshold_px == 2.5);
  CHECK(options.seed == 9);
  CHECK(options.confidence == RansacOptions().confidence);
  CHECK(options.max_iterations == RansacOptions().max_iterations);
  CHECK(block.Require<int>("min_inliers") == 10);  // the default, written back

  Config typo = Config::Parse("ransac:\n  treshold_px: 2\n", "run.yaml").Block("ransac");
  GLVL_CHECK_THROWS(RansacOptions::FromConfig(typo), std::invalid_argument,
                    "run.yaml: ransac: unknown key 'treshold_px'; known keys: confidence, "
                    "max_iterations, method, min_inliers, seed, threshold_px");
  Config wrong_type = Config::Parse("ransac:\n  min_inliers: many\n", "run.yaml").Block("ransac");
  GLVL_CHECK_THROWS(RansacOptions::FromConfig(wrong_type), std::invalid_argument,
                    "run.yaml: ransac.min_inliers = 'many' (line 2), expected an integer");
  Config out_of_range = Config::Parse("ransac:\n  confidence: 1.5\n", "run.yaml").Block("ransac");
  GLVL_CHECK_THROWS(RansacOptions::FromConfig(out_of_range), std::invalid_argument,
                    "run.yaml: ransac: RansacOptions.confidence = 1.5, must be in (0, 1)");
  Config unknown_method = Config::Parse("ransac:\n  method: prosac\n", "run.yaml").Block("ransac");
  GLVL_CHECK_THROWS(RansacOptions::FromConfig(unknown_method), std::invalid_argument,
                    "run.yaml: ransac.method = 'prosac', must be one of magsac, usac, ransac");
}

TEST_CASE("HomographyJacobian: matches finite differences of ApplyHomography", "[estimators]") {
  const cv::Matx33d h = TrueMapFromFrame();
  const cv::Point2d p = GENERATE(cv::Point2d(0, 0), cv::Point2d(640, 480), cv::Point2d(1200, 30));
  const cv::Matx22d jacobian = HomographyJacobian(h, p);
  const double step = 1e-3;
  const cv::Point2d dx = (ApplyHomography(h, p + cv::Point2d(step, 0)) -
                          ApplyHomography(h, p - cv::Point2d(step, 0))) /
                         (2 * step);
  const cv::Point2d dy = (ApplyHomography(h, p + cv::Point2d(0, step)) -
                          ApplyHomography(h, p - cv::Point2d(0, step))) /
                         (2 * step);
  CHECK(jacobian(0, 0) == Approx(dx.x).epsilon(1e-6));
  CHECK(jacobian(1, 0) == Approx(dx.y).epsilon(1e-6));
  CHECK(jacobian(0, 1) == Approx(dy.x).epsilon(1e-6));
  CHECK(jacobian(1, 1) == Approx(dy.y).epsilon(1e-6));
  CHECK(cv::determinant(jacobian) > 0);
}

TEST_CASE("HomographyAnisotropy: 1 for a similarity, the stretch for an affine stretch",
          "[estimators]") {
  const double c = std::cos(0.7), s = std::sin(0.7);
  CHECK(HomographyAnisotropy({2 * c, -2 * s, 40, 2 * s, 2 * c, -7, 0, 0, 1}, {100, 50}) ==
        Approx(1.0));
  CHECK(HomographyAnisotropy({1.4, 0, 0, 0, 1, 0, 0, 0, 1}, {100, 50}) == Approx(1.4));
  CHECK(HomographyAnisotropy({1, 0, 0, 0, 0.5, 0, 0, 0, 1}, {0, 0}) == Approx(2.0));
}

TEST_CASE("HomographyScale: the mean linear scale, whatever the rotation", "[estimators]") {
  const double c = std::cos(0.7), s = std::sin(0.7);
  CHECK(HomographyScale({2 * c, -2 * s, 40, 2 * s, 2 * c, -7, 0, 0, 1}, {100, 50}) ==
        Approx(2.0));
  CHECK(HomographyScale({1, 0, 0, 0, 0.25, 0, 0, 0, 1}, {0, 0}) == Approx(0.5));  // sqrt(1 * 0.25)
  CHECK(HomographyScale({-3, 0, 0, 0, 3, 0, 0, 0, 1}, {5, 5}) == Approx(3.0));    // mirrored
}

TEST_CASE("HomographyLog10Nfa: known answer, and chance alignments are not significant",
          "[estimators]") {
  // Five correspondences 1 px off under the identity, on a 100 x 100 px target: the only inlier
  // set is all five, NFA = (5 - 4) C(5, 5) C(5, 4) (pi 1^2 / 10^4)^1.
  const std::vector<cv::Point2d> source = {{10, 10}, {80, 15}, {50, 50}, {20, 70}, {75, 80}};
  std::vector<cv::Point2d> target = source;
  for (cv::Point2d& p : target) p.x += 1;
  CHECK(HomographyLog10Nfa(source, target, cv::Matx33d::eye(), 1e4) ==
        Approx(std::log10(5 * M_PI / 1e4)).epsilon(1e-9));
  // Four are too few to say anything.
  CHECK(std::isinf(HomographyLog10Nfa({source.begin(), source.begin() + 4},
                                      {target.begin(), target.begin() + 4}, cv::Matx33d::eye(),
                                      1e4)));

  // The true model of 300 correspondences, 60% inliers with 1 px noise, is highly significant.
  const test::Correspondences data = MakeCorrespondences(300, 0.4, 1.0, 7);
  std::vector<cv::Point2f> targets(data.target.begin(), data.target.end());
  const double area = cv::boundingRect(targets).area();  // where the targets fall
  CHECK(HomographyLog10Nfa(data.source, data.target, TrueMapFromFrame(), area) < -100);
  // Targets uniform over their 1000 x 1000 px square, unrelated to the sources: whatever the
  // model, chance alone explains its best inliers (a-contrario: P(log10 NFA < -2) <= 1%).
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<double> uniform(0, 1000);
    std::vector<cv::Point2d> from, to;
    for (int i = 0; i < 300; ++i) {
      from.emplace_back(uniform(random), uniform(random));
      to.emplace_back(uniform(random), uniform(random));
    }
    CAPTURE(seed);
    CHECK(HomographyLog10Nfa(from, to, cv::Matx33d::eye(), 1e6) > -2);
  }

  CHECK_THROWS_WITH(HomographyLog10Nfa(source, {target.begin(), target.begin() + 3},
                                       cv::Matx33d::eye(), 1e4),
                    Catch::Contains("5 source points but 3 target points"));
  CHECK_THROWS_WITH(HomographyLog10Nfa(source, target, cv::Matx33d::eye(), 0),
                    Catch::Contains("target area 0, must be > 0"));
}

}  // namespace
}  // namespace glvl
