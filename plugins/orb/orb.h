// The "orb" detector plugin: ORB keypoints and binary descriptors (Rublee et al. 2011), via
// cv::ORB. Fast, less distinctive than SIFT; descriptors are 32 CV_8U bytes (256 bits) compared
// with the Hamming norm.
//
//   RegisterOrbPlugin(&DetectorRegistry());
//   Config block = Config::Parse("name: orb\nmax_features: 2000\n");
//   std::unique_ptr<Detector> orb = DetectorRegistry().Create(block);
#pragma once

#include <string>

#include "libglvl/feature/detector.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/registry.h"

namespace glvl {

struct OrbOptions {
  // Keep at most this many features, strongest (highest Harris score) first. > 0. ORB spreads
  // them over the pyramid levels, more at the finer ones.
  int max_features = 4000;
  // Scale ratio between pyramid levels. > 1; 2 halves the image each level (fast, poorer scale
  // coverage), values near 1 need more levels for the same range. OpenCV's value is 1.2.
  double scale_factor = 1.2;
  // Number of pyramid levels. >= 1; with scale_factor 1.2, 8 levels span a scale range of 3.6.
  int levels = 8;
  // FAST corner threshold: the intensity difference, in grey levels, between a corner and its ring.
  // In [0, 255]; larger gives fewer, stronger corners.
  int fast_threshold = 20;
  // Border, in pixels, where no keypoint is detected. >= 0; about patch_size.
  int edge_threshold = 31;
  // Side of the patch the oriented BRIEF descriptor samples, in pixels at each level. >= 2.
  int patch_size = 31;

  // False, with a message such as "OrbOptions.max_features = -1, must be > 0", when a field is out
  // of range.
  bool IsValid(std::string* error) const;

  // Reads every field from `block` with Config::Read() (absent keys keep their defaults and are
  // written back), accepts `name`, and throws std::invalid_argument on any other key (listing the
  // known ones) or an invalid value (with the IsValid() message).
  static OrbOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, OrbOptions* o);

// Registers the "orb" detector, configured by OrbOptions. Idempotent.
void RegisterOrbPlugin(Registry<Detector>* registry);

}  // namespace glvl
