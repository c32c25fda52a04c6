#include "libglvl/estimators/homography_refinement.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>

#include "libglvl/estimators/homography.h"
#include "libglvl/util/check.h"

namespace glvl {
namespace {

// ceres::Covariance (DENSE_SVD) logs an error and fails when the reciprocal condition number of
// J^T J is below 1e-14. The library never prints, so a Jacobian worse than this stricter bound is
// reported as "no covariance" before Ceres sees it.
constexpr double kMinReciprocalCondition = 1e-12;

using Matrix8d = Eigen::Matrix<double, 8, 8>;

// Hartley's normalisation: the similarity that moves the centroid of `points` to the origin and
// makes their mean distance from it sqrt(2). False when the points coincide.
bool HartleyNormalization(const std::vector<cv::Point2d>& points, cv::Matx33d* transform,
                          double* scale) {
  cv::Point2d centroid(0, 0);
  for (const cv::Point2d& p : points) centroid += p;
  centroid *= 1.0 / static_cast<double>(points.size());
  double mean_distance = 0;
  for (const cv::Point2d& p : points) mean_distance += cv::norm(p - centroid);
  mean_distance /= static_cast<double>(points.size());
  if (!(mean_distance > 0) || !std::isfinite(mean_distance)) return false;
  *scale = std::sqrt(2.0) / mean_distance;
  *transform = cv::Matx33d(*scale, 0, -*scale * centroid.x,  //
                           0, *scale, -*scale * centroid.y,  //
                           0, 0, 1);
  return true;
}

cv::Matx33d SimilarityInverse(const cv::Matx33d& t) {
  const double s = t(0, 0);
  return cv::Matx33d(1 / s, 0, -t(0, 2) / s, 0, 1 / s, -t(1, 2) / s, 0, 0, 1);
}

// The residual target - H * source of one correspondence, in target pixels, for the 8 parameters
// of the homography between normalised coordinates (H(2, 2) = 1).
struct ReprojectionError {
  ReprojectionError(const cv::Point2d& source, const cv::Point2d& target, double pixels_per_unit)
      : source_(source), target_(target), pixels_per_unit_(pixels_per_unit) {}

  template <typename T>
  bool operator()(const T* h, T* residual) const {
    const T w = h[6] * source_.x + h[7] * source_.y + 1.0;
    const T u = (h[0] * source_.x + h[1] * source_.y + h[2]) / w;
    const T v = (h[3] * source_.x + h[4] * source_.y + h[5]) / w;
    residual[0] = (target_.x - u) * pixels_per_unit_;
    residual[1] = (target_.y - v) * pixels_per_unit_;
    return true;
  }

  static ceres::CostFunction* Create(const cv::Point2d& source, const cv::Point2d& target,
                                     double pixels_per_unit) {
    return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 8>(
        new ReprojectionError(source, target, pixels_per_unit));
  }

  cv::Point2d source_;
  cv::Point2d target_;
  double pixels_per_unit_;
};

ceres::LossFunction* MakeLoss(const RefinementOptions& options) {
  switch (options.loss) {
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(options.loss_scale_px);
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(options.loss_scale_px);
    case RobustLoss::kSoftL1:
      return new ceres::SoftLOneLoss(options.loss_scale_px);
    case RobustLoss::kNone:
      return nullptr;
  }
  return nullptr;
}

double RmsError(const cv::Matx33d& h, const std::vector<cv::Point2d>& source,
                const std::vector<cv::Point2d>& target) {
  double sum = 0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    const cv::Point2d d = target[i] - ApplyHomography(h, source[i]);
    sum += d.dot(d);
  }
  return std::sqrt(sum / static_cast<double>(source.size()));
}


// The Jacobian of the 8 parameters of H = normalise(t_inverse * H_n * s) (normalise: divide by
// the (2, 2) entry) with respect to the 8 parameters of H_n, where `full` = t_inverse * H_n * s
// before normalisation.
Matrix8d ParameterJacobian(const cv::Matx33d& t_inverse, const cv::Matx33d& s,
                           const cv::Matx33d& full) {
  // d full(i, j) / d H_n(k, l) = t_inverse(i, k) * s(l, j): a 9x9 linear map, of which the 8
  // columns of the free parameters (all but (2, 2)) are used.
  Eigen::Matrix<double, 9, 8> linear;
  for (int ij = 0; ij < 9; ++ij) {
    for (int kl = 0; kl < 8; ++kl) {
      linear(ij, kl) = t_inverse(ij / 3, kl / 3) * s(kl % 3, ij % 3);
    }
  }
  // d (full(m) / full(8)) = d full(m) / full(8) - full(m) d full(8) / full(8)^2.
  Eigen::Matrix<double, 8, 9> normalise = Eigen::Matrix<double, 8, 9>::Zero();
  const double f8 = full.val[8];
  for (int m = 0; m < 8; ++m) {
    normalise(m, m) = 1 / f8;
    normalise(m, 8) = -full.val[m] / (f8 * f8);
  }
  return normalise * linear;
}

// Checks RefineHomography()'s arguments and returns the inlier correspondences.
void CollectInliers(const std::vector<cv::Point2d>& source, const std::vector<cv::Point2d>& target,
                    const std::vector<char>& inlier_mask, const cv::Matx33d& initial,
                    const RefinementOptions& options, std::vector<cv::Point2d>* inlier_source,
                    std::vector<cv::Point2d>* inlier_target) {
  GLVL_CHECK_ARG(source.size() == target.size(),
                 "RefineHomography: " << source.size() << " source points but " << target.size()
                                      << " target points");
  GLVL_CHECK_ARG(inlier_mask.empty() || inlier_mask.size() == source.size(),
                 "RefineHomography: inlier_mask has " << inlier_mask.size() << " entries for "
                                                      << source.size() << " correspondences");
  GLVL_CHECK_ARG(IsFiniteHomography(initial),
                 "RefineHomography: the initial homography is not finite");
  ThrowIfInvalid(options);
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (!inlier_mask.empty() && !inlier_mask[i]) continue;
    GLVL_CHECK_ARG(std::isfinite(source[i].x) && std::isfinite(source[i].y) &&
                       std::isfinite(target[i].x) && std::isfinite(target[i].y),
                   "RefineHomography: correspondence " << i << " is not finite: " << source[i]
                                                       << " -> " << target[i]);
    inlier_source->push_back(source[i]);
    inlier_target->push_back(target[i]);
  }
}

// One residual block per inlier, in the normalised coordinates (s and t: Hartley's similarities),
// each scaled back to target pixels.
void AddPointResiduals(const cv::Matx33d& s, const cv::Matx33d& t,
                       const std::vector<cv::Point2d>& inlier_source,
                       const std::vector<cv::Point2d>& inlier_target, double pixels_per_unit,
                       const RefinementOptions& options, double* parameters,
                       ceres::Problem* problem) {
  for (std::size_t i = 0; i < inlier_source.size(); ++i) {
    const cv::Point3d p = s * cv::Point3d(inlier_source[i].x, inlier_source[i].y, 1);
    const cv::Point3d q = t * cv::Point3d(inlier_target[i].x, inlier_target[i].y, 1);
    problem->AddResidualBlock(ReprojectionError::Create({p.x, p.y}, {q.x, q.y}, pixels_per_unit),
                              MakeLoss(options), parameters);
  }
}

ceres::Solver::Options SolverOptions(const RefinementOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-10;
  solver_options.parameter_tolerance = 1e-10;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  return solver_options;
}

// The covariance of the 8 normalised parameters at the solution of `problem` (n points), or
// false when there is none (too few points, a near-singular Jacobian, Ceres fails).
bool SandwichCovariance(ceres::Problem* problem, double* parameters, int n,
                        const RefinementOptions& options, Matrix8d* normalised_covariance) {
  // At the solution, the robust loss is a least-squares problem with weights
  // w_i = rho'(s_i) per point (Ceres corrects the Jacobian of a block by sqrt(w_i) for these
  // losses, whose rho'' <= 0). With residual variance s^2, the weighted estimate has the sandwich
  // covariance
  //   s^2 (J^T W J)^-1 (J^T W^2 J) (J^T W J)^-1,
  // which is s^2 (J^T J)^-1 for the plain loss. ceres::Covariance gives (J^T W J)^-1.
  const int dof = 2 * n - 8;
  if (dof <= 0) return false;
  ceres::Problem::EvaluateOptions evaluate_options;
  evaluate_options.apply_loss_function = false;
  evaluate_options.num_threads = 1;
  std::vector<double> residuals;
  ceres::CRSMatrix jacobian;
  problem->Evaluate(evaluate_options, nullptr, &residuals, nullptr, &jacobian);
  GLVL_CHECK(jacobian.num_rows == 2 * n && jacobian.num_cols == 8);
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options));
  double ssr = 0;
  Matrix8d bread = Matrix8d::Zero();  // J^T W J
  Matrix8d meat = Matrix8d::Zero();   // J^T W^2 J
  for (int i = 0; i < n; ++i) {
    const double squared_norm =
        residuals[2 * i] * residuals[2 * i] + residuals[2 * i + 1] * residuals[2 * i + 1];
    ssr += squared_norm;
    double rho[3] = {squared_norm, 1, 0};
    if (loss != nullptr) loss->Evaluate(squared_norm, rho);
    Eigen::Matrix<double, 2, 8> block = Eigen::Matrix<double, 2, 8>::Zero();
    for (int r = 0; r < 2; ++r) {
      const int row = 2 * i + r;
      for (int k = jacobian.rows[row]; k < jacobian.rows[row + 1]; ++k) {
        block(r, jacobian.cols[k]) = jacobian.values[k];
      }
    }
    const Matrix8d outer = block.transpose() * block;
    bread += rho[1] * outer;
    meat += rho[1] * rho[1] * outer;
  }
  const Eigen::SelfAdjointEigenSolver<Matrix8d> eigen(bread, Eigen::EigenvaluesOnly);
  if (!(eigen.eigenvalues()(0) > kMinReciprocalCondition * eigen.eigenvalues()(7))) return false;

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.apply_loss_function = true;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {{parameters, parameters}};
  if (!covariance.Compute(blocks, problem)) return false;
  Eigen::Matrix<double, 8, 8, Eigen::RowMajor> bread_inverse;
  if (!covariance.GetCovarianceBlock(parameters, parameters, bread_inverse.data())) {
    return false;
  }
  *normalised_covariance = (ssr / dof) * Matrix8d(bread_inverse) * meat * Matrix8d(bread_inverse);
  return true;
}

}  // namespace

bool RefinementOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(loss_scale_px > 0 && std::isfinite(loss_scale_px), "RefinementOptions.loss_scale_px",
               loss_scale_px, "a finite number > 0");
  GLVL_REQUIRE(max_iterations > 0, "RefinementOptions.max_iterations", max_iterations, "> 0");
  return true;
}

void Bind(Config& block, RefinementOptions* o) {
  ReadEnum(block, "loss", &o->loss, kRobustLossNames);
  block.Read("loss_scale_px", &o->loss_scale_px);
  block.Read("max_iterations", &o->max_iterations);
}

RefinementOptions RefinementOptions::FromConfig(Config& block) {
  return ReadOptions<RefinementOptions>(block);
}

Config RefinementOptions::ToConfig() const { return WriteOptions(*this); }

std::string RefinementReport::BriefReport() const {
  if (!success) return "failure: " + reason;
  return GLVL_MESSAGE("success: " << num_residuals / 2 << " inliers, rms " << initial_rms_px
                                  << " -> " << final_rms_px << " px, "
                                  << (has_covariance ? "with" : "no") << " covariance");
}

RefinementReport RefineHomography(const std::vector<cv::Point2d>& source,
                                  const std::vector<cv::Point2d>& target,
                                  const std::vector<char>& inlier_mask, const cv::Matx33d& initial,
                                  const RefinementOptions& options) {
  std::vector<cv::Point2d> inlier_source;
  std::vector<cv::Point2d> inlier_target;
  CollectInliers(source, target, inlier_mask, initial, options, &inlier_source, &inlier_target);
  const int n = static_cast<int>(inlier_source.size());

  RefinementReport report;
  report.target_from_source = initial;
  if (initial(2, 2) != 0) {
    report.target_from_source = initial * (1.0 / initial(2, 2));
    report.target_from_source(2, 2) = 1;
  }
  if (n < 4) {
    report.reason =
        GLVL_MESSAGE("only " << n << " inliers, need at least 4 to refine a homography");
    return report;
  }
  report.num_residuals = 2 * n;
  report.initial_rms_px = RmsError(initial, inlier_source, inlier_target);

  // Normalised coordinates: H_n = t * H * s^-1, with the parameters of H_n optimised.
  cv::Matx33d s;
  cv::Matx33d t;
  double source_scale = 0;
  double target_scale = 0;
  if (!HartleyNormalization(inlier_source, &s, &source_scale) ||
      !HartleyNormalization(inlier_target, &t, &target_scale)) {
    report.reason = "the inlier source or target points all coincide";
    return report;
  }
  const cv::Matx33d t_inverse = SimilarityInverse(t);
  cv::Matx33d h_normalised = t * initial * SimilarityInverse(s);
  // H_n(2, 2) is, up to a factor, the homogeneous w of the source centroid.
  if (!(std::abs(h_normalised(2, 2)) > 1e-12 * cv::norm(h_normalised))) {
    report.reason = "the initial homography sends the centroid of the inliers to infinity";
    return report;
  }
  h_normalised *= 1.0 / h_normalised(2, 2);
  double parameters[8];
  for (int k = 0; k < 8; ++k) parameters[k] = h_normalised.val[k];

  ceres::Problem problem;
  AddPointResiduals(s, t, inlier_source, inlier_target, 1.0 / target_scale, options, parameters,
                    &problem);

  const ceres::Solver::Options solver_options = SolverOptions(options);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    report.reason = "the Ceres refinement found no usable solution: " + summary.message;
    return report;
  }

  cv::Matx33d refined_normalised;
  for (int k = 0; k < 8; ++k) refined_normalised.val[k] = parameters[k];
  refined_normalised.val[8] = 1;
  const cv::Matx33d full = t_inverse * refined_normalised * s;
  if (!IsFiniteHomography(full) || !(std::abs(full(2, 2)) > 1e-12 * cv::norm(full))) {
    report.reason = "the refined homography sends the source origin (0, 0) to infinity";
    return report;
  }
  report.target_from_source = full * (1.0 / full(2, 2));
  report.target_from_source(2, 2) = 1;  // exactly, not to rounding
  report.final_rms_px = RmsError(report.target_from_source, inlier_source, inlier_target);
  report.success = true;

  Matrix8d normalised_covariance;
  if (!SandwichCovariance(&problem, parameters, n, options, &normalised_covariance)) return report;
  const Matrix8d to_pixels = ParameterJacobian(t_inverse, s, full);
  report.covariance = to_pixels * normalised_covariance * to_pixels.transpose();
  report.covariance = (report.covariance + report.covariance.transpose()) / 2;  // exactly symmetric
  report.has_covariance = report.covariance.allFinite();
  return report;
}

cv::Matx22d MapPointCovariance(const cv::Matx33d& target_from_source, const Matrix8d& covariance,
                               const cv::Point2d& source_point) {
  GLVL_CHECK_ARG(IsFiniteHomography(target_from_source) && target_from_source(2, 2) != 0,
                 "MapPointCovariance: the homography must be finite with H(2, 2) != 0, got "
                     << target_from_source);
  const cv::Matx33d h = target_from_source * (1.0 / target_from_source(2, 2));
  const double x = source_point.x;
  const double y = source_point.y;
  const double w = h(2, 0) * x + h(2, 1) * y + 1;
  const cv::Point2d q = ApplyHomography(h, source_point);
  // u = (h0 x + h1 y + h2) / w, v = (h3 x + h4 y + h5) / w, w = h6 x + h7 y + 1.
  Eigen::Matrix<double, 2, 8> jacobian;
  jacobian << x, y, 1, 0, 0, 0, -q.x * x, -q.x * y,  //
      0, 0, 0, x, y, 1, -q.y * x, -q.y * y;
  jacobian /= w;
  const Eigen::Matrix2d result = jacobian * covariance * jacobian.transpose();
  return cv::Matx22d(result(0, 0), result(0, 1), result(1, 0), result(1, 1));
}

double ImageRotationDeg(const cv::Matx33d& target_from_source, const cv::Point2d& source_point) {
  const cv::Matx22d jacobian = HomographyJacobian(target_from_source, source_point);
  // The image of the source's up (0, -1), and its clockwise angle from the target's up (0, -1):
  // a vector at clockwise angle theta from up is (sin theta, -cos theta) when y points down.
  const double up_x = -jacobian(0, 1);
  const double up_y = -jacobian(1, 1);
  const double degrees = std::atan2(up_x, -up_y) * (180.0 / CV_PI);
  return degrees <= -180.0 ? degrees + 360.0 : degrees;
}

}  // namespace glvl
