#include "libglvl/tracking/frame_odometry.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "libglvl/util/check.h"

namespace glvl {

bool OdometryOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(max_size >= 64, "OdometryOptions.max_size", max_size, ">= 64");
  GLVL_REQUIRE(max_anisotropy >= 1, "OdometryOptions.max_anisotropy", max_anisotropy, ">= 1");
  GLVL_REQUIRE(max_scale_change >= 1, "OdometryOptions.max_scale_change", max_scale_change,
               ">= 1");
  return ransac.IsValid(error);
}

void Bind(Config& block, OdometryOptions* o) {
  block.Read("max_size", &o->max_size);
  block.Read("max_anisotropy", &o->max_anisotropy);
  block.Read("max_scale_change", &o->max_scale_change);
  // A plugin block without a name is the default plugin with the block's keys over its defaults.
  for (auto [key, plugin] :
       {std::pair{"detector", &o->detector}, std::pair{"matcher", &o->matcher}}) {
    Config given = block.Block(key);
    if (!given.Has("name")) {
      Config merged = plugin->Clone();
      merged.Merge(given);
      given.Merge(merged);
    }
    *plugin = given;
  }
  BindBlock(block, "ransac", &o->ransac);  // over DefaultRansac(): absent keys keep its values
}

OdometryOptions OdometryOptions::FromConfig(Config& block) {
  return ReadOptions<OdometryOptions>(block);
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
  // Clones: creating a plugin writes its defaults into its block, which other copies share.
  Config detector = options.detector.Clone();
  impl_->detector = DetectorRegistry().Create(detector);
  Config matcher = options.matcher.Clone();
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
