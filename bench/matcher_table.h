// The matcher-level table: each method's detector, matcher and robust homography on image pairs
// of two dates or sensors with exact ground truth, without retrieval or georeferencing:
//   srif   200 multi-date aerial pairs (LJY-RS/SRIF), a similarity per pair (gt_N.txt);
//   akagi  58 drone frames (winter) against satellite patches (summer), 192 x 192 px, a
//          homography fitted to 7-21 manual control points per pair (N_h_matrix.mat).
// As in the localizer, the first image is scaled (and, for a detector that is not rotation
// invariant, turned) by what altitude and compass would tell it: the truth's scale and rotation
// at the image centre; the translation and every residual are left to the matcher.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

struct ImagePair {
  std::string id;              // "17"
  std::string image0, image1;  // the frame (or newer image) and the map patch (older image)
  cv::Matx33d truth;           // image0 pixels -> image1 pixels (glvl's pixel convention)
};

struct PairSet {
  std::string name;         // "srif", "akagi"
  std::string description;  // one line, for the results
  std::vector<ImagePair> pairs;
};

// The pair sets found under options.data/crossdate (none without it).
std::vector<PairSet> MatcherPairSets(const SuiteOptions& options);

// The methods of the table: the presets' detector + matcher + RANSAC (no retrieval), and the
// naive OpenCV baseline (SIFT, ratio 0.8, cv::findHomography with RANSAC).
std::vector<Method> MatcherMethods();

struct MatcherRow {
  std::string set, method;
  int pairs = 0;
  double matches_mean = 0;            // tentative matches per pair
  double correct_mean = 0;            // of which within kCorrectPx of the truth
  double precision_pct = 0;           // correct / tentative, over all pairs
  double solved_5px_pct = 0;          // pairs whose homography puts the corners within 5 px
  double solved_10px_pct = 0;         //   ... within 10 px
  double corner_error_median_px = 0;  // over all pairs (a failed fit counts as infinite)
  double time_median_s = 0;           // detection of both images, matching and the homography
  std::vector<double> corner_errors_px;  // per pair, in pair order (1e9: no fit)
};
// Its fields in a cached row file (libglvl/util/options.h).
void Bind(Config& block, MatcherRow* row);

// A match is correct when the truth maps its first keypoint within this many pixels of its second.
constexpr double kCorrectPx = 5;

// Runs `method` on every pair of `set`; progress on stderr.
MatcherRow RunMatcherRow(const PairSet& set, const Method& method);

// Rows travel from the child to the driver as a config file (YAML), as RowResult does.
void SaveMatcherRow(const MatcherRow& row, const std::string& path);
MatcherRow LoadMatcherRow(const std::string& path);

}  // namespace glvl::bench
