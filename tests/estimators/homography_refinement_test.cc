#include "libglvl/estimators/homography_refinement.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/estimators/homography.h"
#include "tests/estimators/synthetic_views.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

using test::MakeCorrespondences;
using test::TrueMapFromFrame;

const cv::Point2d kFrameCentre(test::kFrameWidth / 2, test::kFrameHeight / 2);

// The rms over the true inliers of ||target - H * source||.
double RmsOverTrueInliers(const cv::Matx33d& h, const test::Correspondences& data) {
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < data.source.size(); ++i) {
    if (!data.is_inlier[i]) continue;
    const cv::Point2d d = data.target[i] - ApplyHomography(h, data.source[i]);
    sum += d.dot(d);
    ++count;
  }
  return std::sqrt(sum / count);
}

// sqrt(trace / 2): the mean standard deviation per axis of the mapped centre.
double CentreSigma(const RefinementReport& report) {
  const cv::Matx22d cov =
      MapPointCovariance(report.target_from_source, report.covariance, kFrameCentre);
  return std::sqrt((cov(0, 0) + cov(1, 1)) / 2);
}

TEST_CASE("RefineHomography: improves the RANSAC estimate over its inliers", "[estimators]") {
  const RansacMethod method =
      GENERATE(RansacMethod::kMagsac, RansacMethod::kUsac, RansacMethod::kRansac);
  CAPTURE(NameOf(method, kRansacMethodNames));
  const test::Correspondences data = MakeCorrespondences(300, 0.4, 1.0, 11);
  RansacOptions ransac;
  ransac.method = method;
  const HomographyReport estimate = EstimateHomography(data.source, data.target, ransac);
  REQUIRE(estimate.success);
  const RefinementReport refined = RefineHomography(data.source, data.target, estimate.inlier_mask,
                                                    estimate.target_from_source, {});
  REQUIRE(refined.success);
  CAPTURE(refined.BriefReport());
  CHECK_THAT(refined.BriefReport(),
             Catch::Matches("success: [0-9]+ inliers, rms .* px, with covariance"));
  CHECK(refined.num_residuals == 2 * estimate.num_inliers);
  CHECK(refined.target_from_source(2, 2) == 1.0);
  // Cauchy weighs points differently from the rms, so allow it a hair above the start.
  CHECK(refined.final_rms_px <= refined.initial_rms_px * (1 + 1e-3));
  CHECK(refined.final_rms_px < 1.5);
  const double before = test::MeanGridError(estimate.target_from_source, TrueMapFromFrame());
  const double after = test::MeanGridError(refined.target_from_source, TrueMapFromFrame());
  CAPTURE(before, after);
  CHECK(after <= before * 1.05);
  CHECK(after < 0.5);
  CHECK(refined.has_covariance);
}

TEST_CASE("RefineHomography: converges from a perturbed start, with every loss", "[estimators]") {
  const RobustLoss loss =
      GENERATE(RobustLoss::kCauchy, RobustLoss::kHuber, RobustLoss::kSoftL1, RobustLoss::kNone);
  CAPTURE(NameOf(loss, kRobustLossNames));
  const test::Correspondences data = MakeCorrespondences(200, 0.0, 1.0, 12);
  // About 10 px off across the frame.
  const cv::Matx33d start = test::ClockwiseSimilarity(1, 1.01, 5, -3) * TrueMapFromFrame();
  RefinementOptions options;
  options.loss = loss;
  const RefinementReport refined = RefineHomography(data.source, data.target, {}, start, options);
  REQUIRE(refined.success);
  CHECK(refined.initial_rms_px > 5);
  CHECK(refined.final_rms_px < refined.initial_rms_px);
  CHECK(refined.final_rms_px == Approx(RmsOverTrueInliers(TrueMapFromFrame(), data)).epsilon(0.05));
  // The same minimum as from the truth itself.
  const RefinementReport from_truth =
      RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), options);
  REQUIRE(from_truth.success);
  CHECK(test::MaxGridError(refined.target_from_source, from_truth.target_from_source) < 1e-4);
  CHECK(test::MeanGridError(refined.target_from_source, TrueMapFromFrame()) < 0.6);
}

TEST_CASE("RefineHomography: a robust loss resists outliers left in the mask", "[estimators]") {
  test::Correspondences data = MakeCorrespondences(200, 0.0, 1.0, 13);
  // Push 10% of the points 6 to 10 px off in one direction, as a biased match cluster would.
  for (std::size_t i = 0; i < data.target.size(); i += 10) data.target[i].x += 6 + (i % 5);
  RefinementOptions plain;
  plain.loss = RobustLoss::kNone;
  const RefinementReport robust =
      RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), {});
  const RefinementReport least_squares =
      RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), plain);
  REQUIRE(robust.success);
  REQUIRE(least_squares.success);
  CHECK(test::MeanGridError(robust.target_from_source, TrueMapFromFrame()) <
        0.5 * test::MeanGridError(least_squares.target_from_source, TrueMapFromFrame()));
}

TEST_CASE("RefineHomography: the centre sigma shrinks as 1/sqrt(n)", "[estimators]") {
  // The rms over 5 seeds of the propagated centre sigma, for 30, 300 and 3000 inliers.
  const int counts[3] = {30, 300, 3000};
  double sigma[3];
  for (int k = 0; k < 3; ++k) {
    double sum = 0;
    for (unsigned seed = 0; seed < 5; ++seed) {
      const test::Correspondences data =
          MakeCorrespondences(counts[k], 0.0, 1.0, 20 + 10 * k + seed);
      const RefinementReport report =
          RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), {});
      REQUIRE(report.success);
      REQUIRE(report.has_covariance);
      sum += std::pow(CentreSigma(report), 2);
    }
    sigma[k] = std::sqrt(sum / 5);
  }
  CAPTURE(sigma[0], sigma[1], sigma[2]);
  // sqrt(10) = 3.16.
  CHECK(sigma[0] / sigma[1] == Approx(std::sqrt(10.0)).epsilon(0.25));
  CHECK(sigma[1] / sigma[2] == Approx(std::sqrt(10.0)).epsilon(0.25));
  // 1 px of noise per coordinate, averaged over 300 points: well under a pixel at the centre.
  CHECK(sigma[1] < 0.3);
}

TEST_CASE("RefineHomography: the covariance is statistically honest", "[estimators]") {
  // Over seeded trials with known Gaussian noise, the true centre lies inside the 1-sigma ellipse
  // of the estimate (Mahalanobis distance^2 <= 2.30 holds for 68% of a 2D Gaussian) about as often
  // as the covariance claims.
  const RobustLoss loss = GENERATE(RobustLoss::kCauchy, RobustLoss::kNone);
  CAPTURE(NameOf(loss, kRobustLossNames));
  RefinementOptions options;
  options.loss = loss;
  const int trials = 200;
  const cv::Point2d truth = ApplyHomography(TrueMapFromFrame(), kFrameCentre);
  int inside = 0;
  for (int trial = 0; trial < trials; ++trial) {
    // 25 points with 1.5 px of noise: the noise fills the Cauchy loss, whose scale is 2 px.
    const test::Correspondences data = MakeCorrespondences(25, 0.0, 1.5, 1000 + trial);
    const RefinementReport report =
        RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), options);
    REQUIRE(report.success);
    REQUIRE(report.has_covariance);
    const cv::Matx22d cov =
        MapPointCovariance(report.target_from_source, report.covariance, kFrameCentre);
    const cv::Vec2d error(ApplyHomography(report.target_from_source, kFrameCentre) - truth);
    const double d2 = (error.t() * cov.inv() * error)[0];
    if (d2 <= 2.30) ++inside;
  }
  const double coverage = static_cast<double>(inside) / trials;
  CAPTURE(coverage);
  CHECK(coverage >= 0.55);
  CHECK(coverage <= 0.80);
}

TEST_CASE("RefineHomography: too few inliers fail, bad inputs throw", "[estimators]") {
  const test::Correspondences data = MakeCorrespondences(6, 0.0, 1.0, 30);
  std::vector<char> mask = {1, 1, 1, 0, 0, 0};
  RefinementReport report =
      RefineHomography(data.source, data.target, mask, TrueMapFromFrame(), {});
  CHECK_FALSE(report.success);
  CHECK(report.reason == "only 3 inliers, need at least 4 to refine a homography");
  CHECK_THAT(report.BriefReport(), Catch::StartsWith("failure: only 3 inliers"));

  // Four points fit exactly and leave no degrees of freedom for a covariance.
  mask[3] = 1;
  report = RefineHomography(data.source, data.target, mask, TrueMapFromFrame(), {});
  CHECK(report.success);
  CHECK_FALSE(report.has_covariance);
  CHECK(report.final_rms_px < 1e-6);

  GLVL_CHECK_THROWS(RefineHomography(data.source, data.target, {1, 1}, TrueMapFromFrame(), {}),
                    std::invalid_argument, "inlier_mask has 2 entries for 6 correspondences");
  std::vector<cv::Point2d> shorter(data.target.begin(), data.target.end() - 1);
  GLVL_CHECK_THROWS(RefineHomography(data.source, shorter, {}, TrueMapFromFrame(), {}),
                    std::invalid_argument, "6 source points but 5 target points");
  cv::Matx33d bad = TrueMapFromFrame();
  bad(0, 1) = std::numeric_limits<double>::infinity();
  GLVL_CHECK_THROWS(RefineHomography(data.source, data.target, {}, bad, {}), std::invalid_argument,
                    "initial homography is not finite");
  RefinementOptions options;
  options.loss_scale_px = -1;
  GLVL_CHECK_THROWS(RefineHomography(data.source, data.target, {}, TrueMapFromFrame(), options),
                    std::invalid_argument, "RefinementOptions.loss_scale_px = -1");
}

TEST_CASE("RefinementOptions: IsValid and FromConfig name the field at fault", "[estimators]") {
  std::string error;
  CHECK(RefinementOptions().IsValid(&error));
  RefinementOptions options;
  options.loss_scale_px = 0;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error == "RefinementOptions.loss_scale_px = 0, must be a finite number > 0");
  options = {};
  options.max_iterations = -5;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error == "RefinementOptions.max_iterations = -5, must be > 0");

  Config config = Config::Parse("refine:\n  loss: huber\n  loss_scale_px: 1.5\n", "run.yaml");
  Config block = config.Block("refine");
  options = RefinementOptions::FromConfig(block);
  CHECK(options.loss == RobustLoss::kHuber);
  CHECK(options.loss_scale_px == 1.5);
  CHECK(options.max_iterations == 50);
  CHECK(block.Require<int>("max_iterations") == 50);  // the default, written back
  Config typo = Config::Parse("refine:\n  loss_scale: 2\n", "run.yaml").Block("refine");
  GLVL_CHECK_THROWS(RefinementOptions::FromConfig(typo), std::invalid_argument,
                    "run.yaml: refine: unknown key 'loss_scale'; known keys: loss, loss_scale_px, "
                    "max_iterations");
  Config bad = Config::Parse("refine:\n  max_iterations: 0\n", "run.yaml").Block("refine");
  GLVL_CHECK_THROWS(RefinementOptions::FromConfig(bad), std::invalid_argument,
                    "run.yaml: refine: RefinementOptions.max_iterations = 0, must be > 0");
  Config tukey = Config::Parse("refine:\n  loss: tukey\n", "run.yaml").Block("refine");
  GLVL_CHECK_THROWS(RefinementOptions::FromConfig(tukey), std::invalid_argument,
                    "run.yaml: refine.loss = 'tukey', must be one of cauchy, huber, soft_l1, none");
}

TEST_CASE("MapPointCovariance: matches a numerical propagation of the parameter covariance",
          "[estimators]") {
  const cv::Matx33d h = TrueMapFromFrame();
  Eigen::Matrix<double, 8, 8> covariance;
  covariance.setRandom();
  covariance = covariance * covariance.transpose() * 1e-10;
  const cv::Point2d p(300, 700);
  // Numerical 2x8 Jacobian of H * p with respect to the 8 parameters.
  Eigen::Matrix<double, 2, 8> jacobian;
  for (int k = 0; k < 8; ++k) {
    const double step = 1e-6 * std::max(1.0, std::abs(h.val[k]));
    cv::Matx33d plus = h;
    cv::Matx33d minus = h;
    plus.val[k] += step;
    minus.val[k] -= step;
    const cv::Point2d d = (ApplyHomography(plus, p) - ApplyHomography(minus, p)) / (2 * step);
    jacobian(0, k) = d.x;
    jacobian(1, k) = d.y;
  }
  const Eigen::Matrix2d expected = jacobian * covariance * jacobian.transpose();
  // The result does not depend on the scale of H.
  const cv::Matx22d result = MapPointCovariance(h * 3.0, covariance, p);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) CHECK(result(r, c) == Approx(expected(r, c)).epsilon(1e-5));
  }
  cv::Matx33d singular = h;
  singular(2, 2) = 0;
  GLVL_CHECK_THROWS(MapPointCovariance(singular, covariance, p), std::invalid_argument,
                    "H(2, 2) != 0");
}

TEST_CASE("ImageRotationDeg: known clockwise rotations with scale and translation",
          "[estimators]") {
  const double degrees = GENERATE(0.0, 30.0, -45.0, 170.0, 90.0, -90.0, 180.0);
  const double scale = GENERATE(1.0, 0.3);
  CAPTURE(degrees, scale);
  const cv::Matx33d h = test::ClockwiseSimilarity(degrees, scale, 1234.5, -678.0);
  const double expected = degrees == -180.0 ? 180.0 : degrees;
  CHECK(ImageRotationDeg(h, {0, 0}) == Approx(expected).margin(1e-9));
  CHECK(ImageRotationDeg(h, {640, 480}) == Approx(expected).margin(1e-9));
  // OpenCV's rotation matrix turns anticlockwise on screen for a positive angle.
  const cv::Matx23d opencv = cv::getRotationMatrix2D(cv::Point2f(640, 480), -degrees, scale);
  const cv::Matx33d from_opencv(opencv(0, 0), opencv(0, 1), opencv(0, 2), opencv(1, 0),
                                opencv(1, 1), opencv(1, 2), 0, 0, 1);
  CHECK(ImageRotationDeg(from_opencv, {100, 100}) == Approx(expected).margin(1e-6));
}

TEST_CASE("ImageRotationDeg: the sign convention on screen", "[estimators]") {
  // Turned 90 degrees clockwise, the frame's up (-y) points to the map's right (+x).
  const cv::Matx33d h = test::ClockwiseSimilarity(90, 0.5, 100, 100);
  const cv::Point2d p(10, 20);
  const cv::Point2d up = ApplyHomography(h, p + cv::Point2d(0, -1)) - ApplyHomography(h, p);
  CHECK(up.x == Approx(0.5));
  CHECK(up.y == Approx(0).margin(1e-12));
  CHECK(ImageRotationDeg(h, p) == Approx(90));
  // The synthetic tilted view turns the content 35 degrees clockwise at the frame centre.
  CHECK(ImageRotationDeg(TrueMapFromFrame(), kFrameCentre) == Approx(35).margin(1e-6));
}

}  // namespace
}  // namespace glvl
