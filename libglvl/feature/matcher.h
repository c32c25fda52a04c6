// Matcher: finds corresponding features between two images by descriptor distance.
//
// Two matchers are built in, registered by RegisterBuiltinMatchers() under the names
//  - "bruteforce": exact nearest neighbours; L2 from blocked matrix products of the descriptors
//    (the distances of a block of query rows from one GEMM, blocks in parallel, both directions of
//    the mutual check from the same product), which gives cv::BFMatcher's matches 1.5-1.7x
//    faster one way and 2.6-3.1x with the mutual check; Hamming by cv::BFMatcher;
//  - "flann": approximate nearest neighbours (cv::FlannBasedMatcher), faster on large sets:
//    randomised KD-trees for L2 descriptors, multi-probe LSH for Hamming ones; seeded, so the same
//    input always gives the same matches.
// Both take the distance, L2 or Hamming, from the features' norm, find the two nearest train
// features of each query feature, and apply the same ratio test and mutual check (MatcherOptions).
//
//   RegisterBuiltinMatchers(&MatcherRegistry());
//   Config block = Config::Parse("name: flann\nratio: 0.8\n");
//   std::unique_ptr<Matcher> matcher = MatcherRegistry().Create(block);
//   std::vector<cv::DMatch> matches = matcher->Match(frame_features, map_features);
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/registry.h"

namespace glvl {

struct MatcherOptions {
  // Lowe's (2004) ratio test: a match is kept only when its distance is below `ratio` times the
  // distance to the second-nearest train feature. In (0, 1]; 1 disables the test. 0.8 is Lowe's
  // value for SIFT. A query feature with a single candidate (a train set of one feature, or LSH
  // finding one neighbour) cannot be tested and is kept.
  double ratio = 0.8;
  // Keep only mutual nearest neighbours: the query feature must also be the nearest query feature
  // of its train feature (OpenCV's cross check).
  bool mutual = true;
  // Keep at most this many matches, smallest distance first; 0 keeps all. >= 0.
  int max_matches = 0;

  // False, with a message such as "MatcherOptions.ratio = 1.5, must be in (0, 1]", when a field is
  // out of range.
  bool IsValid(std::string* error) const;

  // Reads every field from `block` with Config::Read() (absent keys keep their defaults and are
  // written back), accepts `name` (which picks the matcher), and throws std::invalid_argument on
  // any other key (listing the known ones) or an invalid value (with the IsValid() message).
  static MatcherOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, MatcherOptions* o);

class Matcher {
 public:
  virtual ~Matcher() = default;

  // Matches each query feature to its nearest train feature and keeps those that pass the
  // options' tests. DMatch::queryIdx and trainIdx index query and train; distance is the L2
  // distance (not squared) or the number of differing bits. Sorted by distance, then queryIdx,
  // then trainIdx. Returns nothing when either side has no features. Throws std::invalid_argument
  // when the two sides have different norms or descriptor widths, or either side does not have one
  // descriptor row per keypoint of the type its norm implies. Safe to call from several threads.
  virtual std::vector<cv::DMatch> Match(const Features& query, const Features& train) const = 0;

  // The registered name ("flann").
  virtual std::string Name() const = 0;
};

// The registry of matchers (kind "matcher"). Empty until RegisterBuiltinMatchers() is called.
Registry<Matcher>& MatcherRegistry();

// Registers "bruteforce" and "flann", both configured by MatcherOptions. Idempotent.
void RegisterBuiltinMatchers(Registry<Matcher>* registry);

}  // namespace glvl
