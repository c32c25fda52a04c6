// The naive baseline of the benchmark: plain OpenCV, no retrieval and none of glvl's pipeline.
//
// Once per map: the whole map is read at the index resolution of the sift preset and SIFT
// (OpenCV defaults, strongest max_map_features kept) is detected over all of it; a FLANN KD-tree
// index is built over the descriptors (or they are kept for brute force). Per frame: the frame is
// scaled to the map resolution from its altitude and focal length (as glvl does), SIFT is detected
// on it, every descriptor is matched to its two nearest map descriptors (Lowe's ratio test),
// cv::findHomography (RANSAC) fits the homography, and the principal point is mapped into the map
// and georeferenced. This is what a first attempt with OpenCV's tutorials looks like; it is a
// baseline, not library code.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "libglvl/georef/geo_map.h"
#include "libglvl/localization/fix.h"
#include "libglvl/localization/localizer.h"

namespace glvl::bench {

struct NaiveOptions {
  // Metres per pixel the map is read at (the sift preset's index resolution).
  double resolution_m = 0.25;
  // Keep at most this many map features, strongest first (SIFT's nfeatures).
  int max_map_features = 200000;
  // Nearest neighbours: false: exact (cv::BFMatcher, L2); true: approximate (cv::FlannBasedMatcher,
  // 5 KD-trees, 50 checks, as in OpenCV's feature-homography tutorial).
  bool flann = false;
  // Lowe's ratio test, as in OpenCV's feature-homography tutorial.
  double ratio = 0.75;
  // cv::findHomography RANSAC reprojection threshold (map pixels) and the inliers a fix needs
  // (the sift preset's min_inliers).
  double ransac_threshold_px = 3;
  int min_inliers = 10;
};

class NaiveSiftBaseline {
 public:
  NaiveSiftBaseline(const GeoMap& map, const NaiveOptions& options);

  // The fix of one frame (8-bit BGR or gray); time_s is the wall-clock time of this call.
  Fix Localize(const cv::Mat& image, const FrameInput& frame) const;

  double build_seconds() const { return build_seconds_; }
  long map_features() const { return map_features_; }
  double resolution_m() const { return resolution_m_; }
  cv::Size map_size() const { return map_size_; }

 private:
  GeoMap map_;
  NaiveOptions options_;
  double resolution_m_ = 0;
  double scale_ = 1;  // map pixels per read pixel
  cv::Size map_size_;
  std::vector<cv::KeyPoint> keypoints_;
  cv::Ptr<cv::DescriptorMatcher> matcher_;  // trained on the map's descriptors
  long map_features_ = 0;
  double build_seconds_ = 0;
};

}  // namespace glvl::bench
