// The "sift" detector plugin: SIFT keypoints (Lowe 2004) with RootSIFT descriptors, via cv::SIFT.
//
//   RegisterSiftPlugin(&DetectorRegistry());
//   Config block = Config::Parse("name: sift\nmax_features: 2000\n");
//   std::unique_ptr<Detector> sift = DetectorRegistry().Create(block);
//
// Descriptors are 128 CV_32F values compared with the L2 norm.
#pragma once

#include <string>

#include "libglvl/feature/detector.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/registry.h"

namespace glvl {

struct SiftOptions {
  // Keep at most this many features, strongest (highest DoG contrast) first. > 0. 4000 covers a
  // 12 MP drone frame well; fewer is faster to match.
  int max_features = 4000;
  // Scale levels per octave of the difference-of-Gaussians pyramid. >= 1. Lowe's value is 3.
  int octave_layers = 3;
  // Lowe's contrast threshold: weak extrema in flat regions are dropped. >= 0; larger gives fewer
  // features. OpenCV divides it by octave_layers, so 0.04 with 3 layers is Lowe's 0.03 per layer.
  double contrast_threshold = 0.04;
  // Lowe's edge threshold r: extrema whose principal curvature ratio exceeds r (edge-like, poorly
  // localised) are dropped. > 0; larger keeps more. Lowe's value is 10.
  double edge_threshold = 10;
  // Blur of the first octave, in pixels. > 0. Lowe's value is 1.6; lower it for soft images.
  double sigma = 1.6;
  // RootSIFT (Arandjelovic and Zisserman 2012): L1-normalise each descriptor and take the square
  // root, so that L2 distance compares them like the Hellinger kernel. Better matching at no cost.
  bool root_sift = true;

  // False, with a message such as "SiftOptions.max_features = -1, must be > 0", when a field is
  // out of range.
  bool IsValid(std::string* error) const;

  // Reads every field from `block` with Config::Read() (absent keys keep their defaults and are
  // written back), accepts `name`, and throws std::invalid_argument on any other key (listing the
  // known ones) or an invalid value (with the IsValid() message).
  static SiftOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, SiftOptions* o);

// Registers the "sift" detector, configured by SiftOptions. Idempotent.
void RegisterSiftPlugin(Registry<Detector>* registry);

}  // namespace glvl
