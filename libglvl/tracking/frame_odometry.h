// FrameOdometry: the motion between consecutive frames of a flight, as a homography.
//
// Consecutive frames of a drone flight overlap by 80-95% and come from the same camera minutes
// apart at most, so they match each other far more easily than either matches a map of another
// date. The ground is the plane: the homography between two frames' (undistorted) pixels carries
// the translation, the turn and the change of altitude between them. The tracker chains it onto
// the last frame's frame -> map homography (Tracker), which turns it into metres on the ground.
//
//   FrameOdometry odometry(options);
//   for (const cv::Mat& image : frames) {
//     const FrameMotion motion = odometry.Next(image, camera);   // first frame: no motion
//     if (motion.success) use(motion.previous_from_current);
//   }
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "libglvl/camera/camera.h"
#include "libglvl/estimators/homography.h"
#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

struct OdometryOptions {
  // Longest side, in pixels, of the copy of each frame that is matched: frame-to-frame motion
  // needs no more, and a 640 px ORB pass takes a few milliseconds. Frames already smaller are
  // used as they are. >= 64.
  int max_size = 640;
  // A motion whose homography stretches the frame centre more than this (the ratio of the
  // singular values of its Jacobian there) or changes the ground scale by more than this factor
  // is rejected as implausible for a camera looking down at flat ground between two frames.
  double max_anisotropy = 1.3;
  double max_scale_change = 1.5;

  // The detector and matcher plugins (`detector`, `matcher` blocks: any registered ones) and the
  // robust fit (`ransac` block). Defaults: 1000 ORB features (FAST threshold 10: blurred frames
  // keep their corners), mutual nearest neighbours with the
  // ratio test at 0.9, MAGSAC++ with 20 inliers.
  Config detector = Config::Parse("name: orb\nmax_features: 1000\nfast_threshold: 10\n",
                                  "odometry defaults");
  Config matcher =
      Config::Parse("name: bruteforce\nratio: 0.9\nmutual: true\n", "odometry defaults");
  RansacOptions ransac = DefaultRansac();

  static RansacOptions DefaultRansac();

  bool IsValid(std::string* error) const;
  // Reads the keys above from `block` (the tracking config's `odometry` block), the defaults of
  // absent ones written back; throws std::invalid_argument naming a bad key or value.
  static OdometryOptions FromConfig(Config& block);
};
void Bind(Config& block, OdometryOptions* o);

// The motion from the previous frame given to FrameOdometry::Next() to the current one.
struct FrameMotion {
  // False without a previous frame (the first one, after Reset(), after a frame without
  // features), or when the two frames do not match: `reason` says why.
  bool success = false;
  std::string reason;
  // Current frame pixels -> previous frame pixels (both at full size, undistorted).
  cv::Matx33d previous_from_current = cv::Matx33d::eye();
  int inliers = 0;
  int matches = 0;
};

class FrameOdometry {
 public:
  // Creates the detector and matcher from the options' blocks (the plugins must be registered).
  explicit FrameOdometry(const OdometryOptions& options);
  ~FrameOdometry();
  FrameOdometry(const FrameOdometry&) = delete;
  FrameOdometry& operator=(const FrameOdometry&) = delete;

  // Detects the features of `image` (8-bit gray or BGR), matches them with those of the previous
  // frame that had features, and makes this frame the previous one when it has features itself
  // (a blank frame keeps the one before, so motion resumes across it). `camera`, when given,
  // undistorts the points (resized to the image).
  FrameMotion Next(const cv::Mat& image, const std::optional<Camera>& camera);
  // True when the last frame given to Next() became the previous one (it had features).
  bool last_frame_kept() const;
  // Forgets the previous frame.
  void Reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
