// Refinement of a homography by robust non-linear least squares (Ceres), with its covariance.
//
// EstimateHomography() gives a model that is good up to its inlier threshold. RefineHomography()
// then minimises the reprojection error in the target image over the inliers with a robust loss,
// and propagates the residual noise into an 8x8 covariance of the homography; MapPointCovariance()
// turns that into the 2x2 uncertainty (in target pixels^2) of a mapped point, such as the frame
// centre, that the localization layer reports with each fix.
//
//   HomographyReport ransac = EstimateHomography(frame_points, map_points, {});
//   RefinementReport refined = RefineHomography(frame_points, map_points, ransac.inlier_mask,
//                                               ransac.target_from_source, {});
//   cv::Matx22d centre_cov = MapPointCovariance(refined.target_from_source, refined.covariance,
//                                               frame_centre);
//
// The 8 parameters of a homography H are its entries in row-major order with H(2, 2) = 1:
//   H = [h0 h1 h2]
//       [h3 h4 h5]
//       [h6 h7 1 ]
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

// The robust loss applied to each squared point distance s = ||target - H * source||^2:
//  kCauchy ("cauchy"):  rho(s) = a^2 log(1 + s / a^2)  (the default: tolerant of leftover outliers)
//  kHuber ("huber"):    rho(s) = s for s <= a^2, else 2 a sqrt(s) - a^2
//  kSoftL1 ("soft_l1"): rho(s) = 2 a^2 (sqrt(1 + s / a^2) - 1)
//  kNone ("none"):      rho(s) = s, plain least squares.
// a is loss_scale_px (Ceres' CauchyLoss(a), HuberLoss(a), SoftLOneLoss(a)).
enum class RobustLoss { kCauchy, kHuber, kSoftL1, kNone };
inline constexpr EnumName<RobustLoss> kRobustLossNames[] = {{RobustLoss::kCauchy, "cauchy"},
                                                            {RobustLoss::kHuber, "huber"},
                                                            {RobustLoss::kSoftL1, "soft_l1"},
                                                            {RobustLoss::kNone, "none"}};

struct RefinementOptions {
  RobustLoss loss = RobustLoss::kCauchy;
  // The scale a of the loss, in target pixels: residuals well below it count fully, larger ones
  // are down-weighted. About 2 to 3 times the keypoint noise; > 0.
  double loss_scale_px = 2.0;
  // Upper bound on the Levenberg-Marquardt iterations; > 0.
  int max_iterations = 50;

  // True when every field is in range; otherwise false with a message naming the field,
  // "RefinementOptions.loss_scale_px = 0, must be a finite number > 0", in *error (when error is
  // not null).
  bool IsValid(std::string* error) const;

  // Reads the fields of the same names from `block` (ReadOptions(), libglvl/util/options.h),
  // writing the defaults of absent ones back into it. Throws std::invalid_argument, naming the
  // key, for a value of the wrong type, an unknown key or loss name (listing the known ones) or a
  // value that IsValid() rejects. ToConfig() is the block that reads back to these options.
  static RefinementOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, RefinementOptions* o);

// The result of RefineHomography(). An expected failure is success = false with a reason.
struct RefinementReport {
  bool success = false;
  // Why the refinement failed, for the user; empty on success.
  std::string reason;
  // The refined homography from source to target pixels, normalised so that (2, 2) = 1. On failure
  // it is the initial homography (normalised when possible).
  cv::Matx33d target_from_source = cv::Matx33d::zeros();
  // Root mean square over the inliers of the point distance ||target - H * source|| in target
  // pixels, before (H = initial) and after refinement. Not what the robust loss minimises, so
  // final_rms_px may exceed initial_rms_px slightly when the loss down-weights some inliers.
  double initial_rms_px = 0;
  double final_rms_px = 0;
  // The number of scalar residuals, 2 per inlier.
  int num_residuals = 0;
  // Covariance of the 8 parameters of target_from_source (see the top of this file), in target
  // pixel units. At the solution the robust loss acts as least squares with a weight
  // w_i = rho'(s_i) per inlier; with W = diag(w), J the Jacobian of the 2n inlier residuals and
  // s^2 = SSR / (2n - 8) the residual variance estimate (SSR: the plain sum of squared residuals,
  // n: the number of inliers), it is the sandwich
  //   s^2 (J^T W J)^-1 (J^T W^2 J) (J^T W J)^-1,
  // which is s^2 (J^T J)^-1 for loss "none". (J^T W J)^-1 comes from ceres::Covariance in
  // Hartley-normalised coordinates; the result is propagated to pixel parameters to first order.
  // Without the weights in the middle, a robust loss would understate the uncertainty.
  // Meaningful only when has_covariance.
  Eigen::Matrix<double, 8, 8> covariance = Eigen::Matrix<double, 8, 8>::Zero();
  // False when there are too few inliers (n <= 4 leaves no residual degrees of freedom) or
  // J^T W J is near rank deficient (reciprocal condition number below 1e-12).
  bool has_covariance = false;

  // One line for logs: "success, 180 inliers, rms 1.02 -> 0.98 px, covariance" or the reason.
  std::string BriefReport() const;
};

// Refines `initial` (target ~ H * source) by minimising
//   sum over inliers i of rho(||target[i] - H * source[i]||^2)
// over the 8 parameters of H with Ceres' Levenberg-Marquardt (autodiff, single-threaded, silent).
// Coordinates are normalised (Hartley: centroid at the origin, mean distance sqrt(2)) for
// conditioning; residuals, loss and covariance are in target pixels regardless. `inlier_mask`
// selects the correspondences (non-zero = used); empty means all.
//
// Fails, with a reason, when fewer than 4 inliers are given, when the inlier source or target
// points all coincide, when `initial` sends the inlier centroid to infinity, when the solver
// returns no usable solution, or when the result sends the source origin to infinity (H(2, 2) = 0
// has no 8-parameter form). Throws std::invalid_argument when the sizes of source, target and a
// non-empty inlier_mask differ, a used coordinate or an entry of `initial` is not finite, or
// options.IsValid() fails.
RefinementReport RefineHomography(const std::vector<cv::Point2d>& source,
                                  const std::vector<cv::Point2d>& target,
                                  const std::vector<char>& inlier_mask, const cv::Matx33d& initial,
                                  const RefinementOptions& options);

// The 2x2 covariance, in target pixels^2, of H * source_point, propagated to first order from the
// 8x8 `covariance` of the parameters of H (as in RefinementReport): J C J^T, with J the 2x8
// Jacobian of the mapped point with respect to the parameters. `target_from_source` is normalised
// to H(2, 2) = 1 first; throws std::invalid_argument when its H(2, 2) is 0 or not finite.
cv::Matx22d MapPointCovariance(const cv::Matx33d& target_from_source,
                               const Eigen::Matrix<double, 8, 8>& covariance,
                               const cv::Point2d& source_point);

// The rotation of the source image as drawn in the target at `source_point`, in degrees in
// (-180, 180]: the clockwise angle, as seen on screen (x right, y down), from the target's up
// direction (-y) to the image under H of the source's up direction (-y) at that point.
//
//                    target up (-y)
//                         ^          image of the source's up (-y) under H at source_point
//                         |        ^
//                         | theta /
//                         |<---->/      theta is measured clockwise from the target's up:
//                         |     /       about +30 degrees in this figure
//                         |    /
//                         |   /
//                         |  /
//                         | /
//                         |/
//      -x  ---------------+---------------> +x   (target pixels)
//                         |
//                         v +y
//
// A frame whose content appears in the map turned 30 degrees clockwise gives 30; one turned 45
// degrees anticlockwise gives -45. For the pure rotation H = [cos t, -sin t; sin t, cos t] (as a
// homography), the result is t in degrees: with y down, that matrix turns vectors clockwise. (It
// is cv::getRotationMatrix2D(centre, -t, scale): OpenCV's positive angle is anticlockwise.)
// Scale and translation do not change the result; a perspective H gives the local rotation at
// `source_point`. When the map's up is north, this is the direction of the frame's up as a
// compass bearing.
double ImageRotationDeg(const cv::Matx33d& target_from_source, const cv::Point2d& source_point);

}  // namespace glvl
