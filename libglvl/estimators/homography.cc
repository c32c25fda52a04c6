#include "libglvl/estimators/homography.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <opencv2/calib3d.hpp>

#include "libglvl/util/check.h"

namespace glvl {
namespace {

// The local Jacobian may squash one direction at most this much relative to the other before the
// model counts as near-singular. Even a 80-degree oblique view foreshortens by only cos(80) = 0.17.
constexpr double kMinJacobianAnisotropy = 1e-2;

// The name of a method in messages.
std::string DisplayName(RansacMethod method) {
  switch (method) {
    case RansacMethod::kMagsac:
      return "MAGSAC++";
    case RansacMethod::kUsac:
      return "USAC";
    case RansacMethod::kRansac:
      return "RANSAC";
  }
  return "RANSAC";
}

cv::UsacParams MakeUsacParams(const RansacOptions& options) {
  // The settings that cv::findHomography() picks for the USAC_MAGSAC and USAC_DEFAULT flags
  // (OpenCV 4.6, usac/ransac_solvers.cpp), spelled out because only UsacParams takes a seed.
  cv::UsacParams params;
  params.confidence = options.confidence;
  params.maxIterations = options.max_iterations;
  params.threshold = options.threshold_px;
  params.randomGeneratorState = options.seed;
  params.isParallel = false;
  params.sampler = cv::SAMPLING_UNIFORM;
  params.neighborsSearch = cv::NEIGH_GRID;
  if (options.method == RansacMethod::kMagsac) {
    params.score = cv::SCORE_METHOD_MAGSAC;
    params.loMethod = cv::LOCAL_OPTIM_SIGMA;
    params.loSampleSize = 75;
    params.loIterations = 15;
  } else {
    params.score = cv::SCORE_METHOD_MSAC;
    params.loMethod = cv::LOCAL_OPTIM_INNER_AND_ITER_LO;
    params.loSampleSize = 16;
    params.loIterations = 15;
  }
  return params;
}


// The reason why `h` is not a plausible view of a nadir camera over the inliers, or "".
std::string CheckGeometry(const cv::Matx33d& h, const std::vector<cv::Point2d>& source,
                          const std::vector<char>& mask) {
  cv::Point2d centroid(0, 0);
  int count = 0;
  int positive_w = 0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (!mask[i]) continue;
    const double w = h(2, 0) * source[i].x + h(2, 1) * source[i].y + h(2, 2);
    if (w > 0) ++positive_w;
    centroid += source[i];
    ++count;
  }
  centroid *= 1.0 / count;
  if (positive_w != 0 && positive_w != count) {
    return GLVL_MESSAGE("degenerate homography: the line it sends to infinity runs through the "
                        << "inliers (" << positive_w << " of " << count << " on one side)");
  }
  const cv::Matx22d jacobian = HomographyJacobian(h, centroid);
  cv::Vec2d singular_values;
  cv::SVD::compute(jacobian, singular_values, cv::SVD::NO_UV);
  if (!(singular_values[1] >= kMinJacobianAnisotropy * singular_values[0]) ||
      !(singular_values[0] > 0)) {
    return GLVL_MESSAGE("near-singular homography: at the inlier centroid it scales one direction "
                        << singular_values[1] << " and the other " << singular_values[0]
                        << " (ratio below " << kMinJacobianAnisotropy << ")");
  }
  // Only the local Jacobian says whether the view is mirrored: the upper-left 2x2 block of H is the
  // Jacobian at the source origin only when the perspective row is (0, 0, 1), and with targets in
  // map pixels in the thousands it carries the translation times that row.
  const double local_det = cv::determinant(jacobian);
  if (!(local_det > 0)) {
    return GLVL_MESSAGE("the homography mirrors the image (determinant of its Jacobian at the "
                        << "inlier centroid " << local_det << "): a nadir camera view never does");
  }
  return "";
}

}  // namespace

bool IsFiniteHomography(const cv::Matx33d& h) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(h.val[i])) return false;
  }
  return true;
}

bool RansacOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(threshold_px > 0 && std::isfinite(threshold_px), "RansacOptions.threshold_px",
               threshold_px, "a finite number > 0");
  GLVL_REQUIRE(confidence > 0 && confidence < 1, "RansacOptions.confidence", confidence,
               "in (0, 1), such as 0.9999");
  GLVL_REQUIRE(max_iterations > 0, "RansacOptions.max_iterations", max_iterations, "> 0");
  GLVL_REQUIRE(min_inliers >= 4, "RansacOptions.min_inliers", min_inliers,
               ">= 4 (a homography needs 4 correspondences)");
  return true;
}

void Bind(Config& block, RansacOptions* o) {
  ReadEnum(block, "method", &o->method, kRansacMethodNames);
  block.Read("threshold_px", &o->threshold_px);
  block.Read("confidence", &o->confidence);
  block.Read("max_iterations", &o->max_iterations);
  block.Read("min_inliers", &o->min_inliers);
  block.Read("seed", &o->seed);
}

RansacOptions RansacOptions::FromConfig(Config& block) { return ReadOptions<RansacOptions>(block); }

Config RansacOptions::ToConfig() const { return WriteOptions(*this); }

cv::Point2d ApplyHomography(const cv::Matx33d& h, const cv::Point2d& p) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  return {(h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w,
          (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w};
}

cv::Matx22d HomographyJacobian(const cv::Matx33d& h, const cv::Point2d& p) {
  // q = (a p + t) / w with w = h20 x + h21 y + h22, so dq/dp = (a - q [h20 h21]) / w.
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  const cv::Point2d q = ApplyHomography(h, p);
  return cv::Matx22d(h(0, 0) - q.x * h(2, 0), h(0, 1) - q.x * h(2, 1),  //
                     h(1, 0) - q.y * h(2, 0), h(1, 1) - q.y * h(2, 1)) *
         (1.0 / w);
}

HomographyReport EstimateHomography(const std::vector<cv::Point2d>& source,
                                    const std::vector<cv::Point2d>& target,
                                    const RansacOptions& options) {
  GLVL_CHECK_ARG(source.size() == target.size(),
                 "EstimateHomography: " << source.size() << " source points but " << target.size()
                                        << " target points");
  ThrowIfInvalid(options);
  for (std::size_t i = 0; i < source.size(); ++i) {
    GLVL_CHECK_ARG(std::isfinite(source[i].x) && std::isfinite(source[i].y) &&
                       std::isfinite(target[i].x) && std::isfinite(target[i].y),
                   "EstimateHomography: correspondence " << i << " is not finite: " << source[i]
                                                         << " -> " << target[i]);
  }
  const int n = static_cast<int>(source.size());
  const std::string name = DisplayName(options.method);

  HomographyReport report;
  report.inlier_mask.assign(source.size(), 0);
  const int needed = std::max(4, options.min_inliers);
  if (n < needed) {
    report.reason = GLVL_MESSAGE("only " << n << " correspondences, need at least " << needed);
    return report;
  }

  cv::Mat h;
  cv::Mat mask;
  try {
    if (options.method == RansacMethod::kRansac) {
      h = cv::findHomography(source, target, cv::RANSAC, options.threshold_px, mask,
                             options.max_iterations, options.confidence);
    } else {
      h = cv::findHomography(source, target, mask, MakeUsacParams(options));
    }
  } catch (const cv::Exception& e) {
    // OpenCV asserts on inputs it cannot handle, such as all points coinciding.
    report.reason = GLVL_MESSAGE(name << " failed in OpenCV: " << e.err);
    return report;
  }
  if (h.empty()) {
    report.reason = GLVL_MESSAGE(name << " found no homography for " << n << " correspondences");
    return report;
  }
  GLVL_CHECK(h.rows == 3 && h.cols == 3 && h.type() == CV_64F);
  GLVL_CHECK(mask.empty() || static_cast<int>(mask.total()) == n);
  cv::Matx33d model(h.ptr<double>());
  if (std::isfinite(model(2, 2)) && model(2, 2) != 0) {
    model *= 1.0 / model(2, 2);
    model(2, 2) = 1;  // exactly, not to rounding
  }
  report.target_from_source = model;
  for (int i = 0; i < n && !mask.empty(); ++i) {
    report.inlier_mask[i] = mask.ptr<uchar>()[i] != 0 ? 1 : 0;
    report.num_inliers += report.inlier_mask[i];
  }

  if (!IsFiniteHomography(model)) {
    report.reason = GLVL_MESSAGE(name << " returned a homography that is not finite");
  } else if (report.num_inliers < options.min_inliers) {
    report.reason = GLVL_MESSAGE(report.num_inliers << " inliers of " << n << " after " << name
                                                    << ", need at least " << options.min_inliers);
  } else {
    report.reason = CheckGeometry(model, source, report.inlier_mask);
  }
  report.success = report.reason.empty();
  return report;
}

double HomographyScale(const cv::Matx33d& h, const cv::Point2d& p) {
  return std::sqrt(std::abs(cv::determinant(HomographyJacobian(h, p))));
}

double HomographyAnisotropy(const cv::Matx33d& h, const cv::Point2d& p) {
  cv::Matx21d singular;
  cv::SVD::compute(HomographyJacobian(h, p), singular, cv::SVD::NO_UV);
  return singular(0) / std::max(singular(1), 1e-12);
}

double HomographyLog10Nfa(const std::vector<cv::Point2d>& source,
                          const std::vector<cv::Point2d>& target,
                          const cv::Matx33d& target_from_source, double target_area_px2) {
  if (source.size() != target.size()) {
    throw std::invalid_argument(GLVL_MESSAGE("HomographyLog10Nfa: " << source.size()
                                             << " source points but " << target.size()
                                             << " target points"));
  }
  if (!(target_area_px2 > 0)) {
    throw std::invalid_argument(
        GLVL_MESSAGE("HomographyLog10Nfa: target area " << target_area_px2 << ", must be > 0"));
  }
  constexpr int kSample = 4;
  const int n = static_cast<int>(source.size());
  if (n <= kSample) return std::numeric_limits<double>::infinity();
  std::vector<double> squared(n);
  for (int i = 0; i < n; ++i) {
    const cv::Point2d d = ApplyHomography(target_from_source, source[i]) - target[i];
    const double e2 = d.dot(d);
    squared[i] = std::isfinite(e2) ? e2 : std::numeric_limits<double>::infinity();
  }
  std::sort(squared.begin(), squared.end());
  const auto log10_choose = [](int a, int b) {
    return (std::lgamma(a + 1.0) - std::lgamma(b + 1.0) - std::lgamma(a - b + 1.0)) /
           std::log(10.0);
  };
  // Residuals below a thousandth of a pixel are rounding: no match is located better.
  constexpr double kMinSquared = 1e-6;
  const double log10_alpha0 = std::log10(M_PI / target_area_px2);
  double best = std::numeric_limits<double>::infinity();
  for (int k = kSample + 1; k <= n; ++k) {
    const double e2 = squared[k - 1];
    if (!std::isfinite(e2)) break;
    const double log10_alpha = std::min(0.0, log10_alpha0 + std::log10(std::max(e2, kMinSquared)));
    const double nfa = std::log10(static_cast<double>(n - kSample)) + log10_choose(n, k) +
                       log10_choose(k, kSample) + (k - kSample) * log10_alpha;
    best = std::min(best, nfa);
  }
  return best;
}

}  // namespace glvl
