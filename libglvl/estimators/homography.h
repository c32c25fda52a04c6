// Robust homography estimation with OpenCV's RANSAC family (MAGSAC++, USAC, classic RANSAC).
//
// GLVL fits map_from_frame from the matched keypoints of a drone frame (source) and a candidate map
// patch (target). The estimate is the starting point of the Ceres refinement in
// homography_refinement.h.
//
//   RansacOptions options;                       // MAGSAC++, 3 px, at least 12 inliers
//   HomographyReport report = EstimateHomography(frame_points, map_points, options);
//   if (!report.success) return Fail(report.reason);
//   cv::Matx33d map_from_frame = report.target_from_source;
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

// The robust estimator:
//  kMagsac ("magsac"): MAGSAC++ (cv::USAC_MAGSAC settings): marginalises over the noise scale, so
//            the result depends little on threshold_px; the recommended default.
//  kUsac ("usac"): OpenCV's USAC with MSAC scoring and local optimisation (cv::USAC_DEFAULT).
//  kRansac ("ransac"): classic RANSAC (cv::RANSAC) followed by OpenCV's Levenberg-Marquardt polish.
enum class RansacMethod { kMagsac, kUsac, kRansac };
inline constexpr EnumName<RansacMethod> kRansacMethodNames[] = {{RansacMethod::kMagsac, "magsac"},
                                                                {RansacMethod::kUsac, "usac"},
                                                                {RansacMethod::kRansac, "ransac"}};

struct RansacOptions {
  RansacMethod method = RansacMethod::kMagsac;
  // Inlier threshold on the reprojection error ||target - H * source||, in target pixels. For
  // kMagsac it is the largest noise scale considered and also defines the returned inlier mask.
  double threshold_px = 3.0;
  // Probability that the sampling finds an all-inlier sample; in (0, 1).
  double confidence = 0.9999;
  // Upper bound on the number of sampling iterations; > 0.
  int max_iterations = 10000;
  // A model with fewer inliers is a failure ("42 inliers of 300 ..."); >= 4, the minimal sample.
  // 10: what the benchmark's presets settled on for RootSIFT and learned features (ORB's asks
  // for 12).
  int min_inliers = 10;
  // Seed of the sampler of kMagsac and kUsac (cv::UsacParams::randomGeneratorState): the same
  // inputs and seed give the same result. OpenCV's classic RANSAC always seeds its own generator
  // with a fixed constant, so kRansac is deterministic and ignores the seed.
  int seed = 0;

  // True when every field is in range; otherwise false with a message naming the field,
  // "RansacOptions.threshold_px = -1, must be > 0", in *error (when error is not null).
  bool IsValid(std::string* error) const;

  // Reads the fields of the same names from `block` (ReadOptions(), libglvl/util/options.h),
  // writing the defaults of absent ones back into it. Throws std::invalid_argument, naming the
  // key, for a value of the wrong type, an unknown key (listing the known ones) or a value that
  // IsValid() rejects. ToConfig() is the block that reads back to these options.
  static RansacOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, RansacOptions* o);

// The result of EstimateHomography(). An expected failure (too few points or inliers, a degenerate
// model) is success = false with a reason, not an exception.
struct HomographyReport {
  bool success = false;
  // Why the estimate failed, for the user; empty on success. Examples:
  //   "only 7 correspondences, need at least 12"
  //   "42 inliers of 300 after MAGSAC++, need at least 50"
  std::string reason;
  // The homography taking source pixels to target pixels, normalised so that (2, 2) = 1. On
  // failure it holds the rejected model when there was one (for diagnostics only), else zeros.
  cv::Matx33d target_from_source = cv::Matx33d::zeros();
  // One entry per correspondence, 1 for an inlier of target_from_source, else 0. Always of the
  // input size (all zeros when no model was found).
  std::vector<char> inlier_mask;
  // The number of non-zero entries of inlier_mask.
  int num_inliers = 0;
};

// Estimates the homography H with target[i] ~ H * source[i] robustly with cv::findHomography, and
// checks the model:
//  - at least max(4, options.min_inliers) correspondences and options.min_inliers inliers;
//  - H finite and its local Jacobian at the inlier centroid orientation-preserving (determinant
//    > 0): a nadir camera view is never mirrored. (The upper-left 2x2 block of H is not tested: far
//    from the map origin it carries the translation times the perspective row.)
//  - not near-singular: the local Jacobian at the inlier centroid squashes no direction by more
//    than a factor of 100 relative to the other;
//  - every inlier on the same side of the line that H sends to infinity.
// A check that fails makes a report with success = false and a reason.
//
// Throws std::invalid_argument when the two vectors differ in size, a coordinate is not finite,
// or options.IsValid() fails. Deterministic: the same inputs and options give the same report.
HomographyReport EstimateHomography(const std::vector<cv::Point2d>& source,
                                    const std::vector<cv::Point2d>& target,
                                    const RansacOptions& options);

// H * point, dehomogenised. The result is not finite when H sends the point to infinity.
cv::Point2d ApplyHomography(const cv::Matx33d& target_from_source, const cv::Point2d& source_point);

// The 2x2 Jacobian d(H * p) / dp of ApplyHomography() at `source_point`: column 0 is the image of a
// unit step along source +x, column 1 along source +y (target pixels per source pixel). Its
// determinant is positive where H preserves orientation.
cv::Matx22d HomographyJacobian(const cv::Matx33d& target_from_source,
                               const cv::Point2d& source_point);

// The mean linear scale of H at `source_point`: sqrt(|det HomographyJacobian()|), target pixels
// per source pixel (times the target's metres per pixel: the ground size of a source pixel).
double HomographyScale(const cv::Matx33d& target_from_source, const cv::Point2d& source_point);

// How much more H stretches one direction than the other at `source_point`: the ratio of the
// singular values of HomographyJacobian() there, >= 1 (1 for a similarity; a nadir view of flat
// ground about 1, a camera tilted t from nadir about 1 / cos t).
double HomographyAnisotropy(const cv::Matx33d& target_from_source, const cv::Point2d& source_point);

// True when every entry of `h` is finite.
bool IsFiniteHomography(const cv::Matx33d& h);

// The a-contrario significance of a homography (Moisan and Stival 2004, as in OpenMVG's
// AC-RANSAC): log10 of the number of false alarms (NFA) of its most significant inlier set.
// With the residuals e_(1) <= ... <= e_(n) of all n correspondences under H, the k closest as
// inliers would arise by chance, from target points spread uniformly over `target_area_px2`,
// with probability alpha_k = pi e_(k)^2 / area each; the NFA counts the (n - 4) C(n, k) C(k, 4)
// ways to pick a model and inliers:
//   log10 NFA = min over k in [5, n] of log10((n - 4) C(n, k) C(k, 4) alpha_k^(k - 4)).
// Below 0 the model is meaningful; the lower, the less a chance alignment explains it. +inf
// with fewer than 5 correspondences. Throws std::invalid_argument when the sizes differ or the
// area is not positive.
double HomographyLog10Nfa(const std::vector<cv::Point2d>& source,
                          const std::vector<cv::Point2d>& target,
                          const cv::Matx33d& target_from_source, double target_area_px2);

}  // namespace glvl
