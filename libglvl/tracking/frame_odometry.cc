#include "libglvl/tracking/frame_odometry.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "libglvl/util/check.h"

namespace glvl {

bool OdometryOptions::IsValid(std::string* error) const {
  std::string ransac_error;
  if (max_size < 64) {
    *error = GLVL_MESSAGE("OdometryOptions.max_size = " << max_size << ", must be >= 64");
  } else if (!(max_anisotropy >= 1)) {
    *error = GLVL_MESSAGE("OdometryOptions.max_anisotropy = " << max_anisotropy
                                                              << ", must be >= 1");
  } else if (!(max_scale_change >= 1)) {
    *error = GLVL_MESSAGE("OdometryOptions.max_scale_change = " << max_scale_change
                                                                << ", must be >= 1");
  } else if (!ransac.IsValid(&ransac_error)) {
    *error = ransac_error;
  } else {
    return true;
  }
  return false;
}

OdometryOptions OdometryOptions::FromConfig(Config& block) {
  OdometryOptions options;
  block.Read("max_size", &options.max_size);
  block.Read("max_anisotropy", &options.max_anisotropy);
  block.Read("max_scale_change", &options.max_scale_change);
  // A plugin block without a name is the default plugin with the block's keys over its defaults.
  for (auto [key, plugin] : {std::pair{"detector", &options.detector},
                             std::pair{"matcher", &options.matcher}}) {
    Config given = block.Block(key);
    if (!given.Has("name")) {
      Config merged = Config::Parse(plugin->ToYaml(), "odometry defaults");
      merged.Merge(given);
      given.Merge(merged);
    }
    *plugin = given;
  }
  Config ransac = block.Block("ransac");
  if (!ransac.Has("min_inliers")) ransac.Set("min_inliers", options.ransac.min_inliers);
  options.ransac = RansacOptions::FromConfig(ransac);
  block.CheckNoUnknownKeys();
  std::string error;
  GLVL_CHECK_ARG(options.IsValid(&error), block.Where() << ": " << error);
  return options;
}

RansacOptions OdometryOptions::DefaultRansac() {
  RansacOptions ransac;
  ransac.min_inliers = 20;  // consecutive frames share hundreds of features
  return ransac;
}

struct FrameOdometry::Impl {
  OdometryOptions options;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<Matcher> matcher;
  // The previous frame with features: its features and their full-size, undistorted points.
  Features previous;
  std::vector<cv::Point2d> previous_points;
  bool last_kept = false;
};

FrameOdometry::FrameOdometry(const OdometryOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string error;
  GLVL_CHECK_ARG(options.IsValid(&error), error);
  impl_->options = options;
  // Copies: creating a plugin writes its defaults into its block, which other copies share.
  Config detector = Config::Parse(options.detector.ToYaml(), "tracking.odometry.detector");
  impl_->detector = DetectorRegistry().Create(detector);
  Config matcher = Config::Parse(options.matcher.ToYaml(), "tracking.odometry.matcher");
  impl_->matcher = MatcherRegistry().Create(matcher);
}

FrameOdometry::~FrameOdometry() = default;

bool FrameOdometry::last_frame_kept() const { return impl_->last_kept; }

void FrameOdometry::Reset() {
  impl_->previous = Features();
  impl_->previous_points.clear();
}

FrameMotion FrameOdometry::Next(const cv::Mat& image, const std::optional<Camera>& camera) {
  Impl& impl = *impl_;
  GLVL_CHECK_ARG(!image.empty() && image.depth() == CV_8U,
                 "FrameOdometry::Next needs an 8-bit gray or BGR image");
  cv::Mat gray;
  if (image.channels() == 1) {
    gray = image;
  } else {
    cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  }
  const double scale =
      std::min(1.0, static_cast<double>(impl.options.max_size) / std::max(gray.cols, gray.rows));
  cv::Mat small = gray;
  if (scale < 1) cv::resize(gray, small, cv::Size(), scale, scale, cv::INTER_AREA);
  Features features = impl.detector->Detect(small);
  const double sx = static_cast<double>(gray.cols) / small.cols;
  const double sy = static_cast<double>(gray.rows) / small.rows;
  std::vector<cv::Point2d> points;
  for (const cv::KeyPoint& keypoint : features.keypoints)
    points.push_back({(keypoint.pt.x + 0.5) * sx - 0.5, (keypoint.pt.y + 0.5) * sy - 0.5});
  if (camera) points = camera->Resized(gray.cols, gray.rows).Undistort(points);

  FrameMotion motion;
  impl.last_kept = !features.empty();
  if (features.empty()) {
    motion.reason = "no features in the frame (blank)";
    return motion;  // the previous frame stays: motion resumes across a blank frame
  }
  if (impl.previous.empty()) {
    motion.reason = "no previous frame to match";
  } else {
    const std::vector<cv::DMatch> matches = impl.matcher->Match(features, impl.previous);
    std::vector<cv::Point2d> source, target;
    for (const cv::DMatch& match : matches) {
      source.push_back(points[match.queryIdx]);
      target.push_back(impl.previous_points[match.trainIdx]);
    }
    motion.matches = static_cast<int>(matches.size());
    const HomographyReport fit = EstimateHomography(source, target, impl.options.ransac);
    motion.inliers = fit.num_inliers;
    const cv::Point2d centre((gray.cols - 1) / 2.0, (gray.rows - 1) / 2.0);
    if (!fit.success) {
      motion.reason = "no motion from the previous frame: " + fit.reason;
    } else if (HomographyAnisotropy(fit.target_from_source, centre) >
               impl.options.max_anisotropy) {
      motion.reason = GLVL_MESSAGE(
          "no motion from the previous frame: the fit stretches the frame "
          << HomographyAnisotropy(fit.target_from_source, centre) << " times (max_anisotropy "
          << impl.options.max_anisotropy << ")");
    } else if (const double change = HomographyScale(fit.target_from_source, centre);
               std::max(change, 1 / change) > impl.options.max_scale_change) {
      motion.reason = GLVL_MESSAGE("no motion from the previous frame: the fit scales the frame "
                                   << change << " times (max_scale_change "
                                   << impl.options.max_scale_change << ")");
    } else {
      motion.success = true;
      motion.previous_from_current = fit.target_from_source;
    }
  }
  impl.previous = std::move(features);
  impl.previous_points = std::move(points);
  return motion;
}

}  // namespace glvl
