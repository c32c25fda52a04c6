// Fix: the localizer's answer for one frame.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace glvl {

struct Fix {
  // False when there is no position; `reason` then says why ("blank frame", "no candidate
  // patch gave 12 inliers (best: 7 in patch 3)"). An expected outcome, not an error.
  bool success = false;
  std::string reason;

  // WGS 84 position of the ground point at the frame centre (the principal point), degrees.
  double lat = 0;
  double lon = 0;
  // Camera heading: the direction of the image's up edge, degrees clockwise from north, [0, 360).
  double heading_deg = 0;
  // 1-sigma position uncertainty: the radius in metres within which the true position lies with
  // 68% probability (from the refined homography's covariance, calibrated; see LocalizerOptions).
  double sigma_m = 0;

  int inliers = 0;             // homography inliers of the chosen patch
  int matches = 0;             // tentative matches with that patch
  int patch = -1;              // index of the chosen patch in the PatchIndex
  double retrieval_score = 0;  // its global-descriptor similarity (0 for exhaustive retrieval)
  int candidates_tried = 0;    // patches matched before deciding
  double frame_mpp = 0;        // ground metres per frame pixel the match implies
  cv::Matx33d map_from_frame = cv::Matx33d::eye();  // frame pixels -> map pixels
  double time_s = 0;                                // wall-clock seconds spent on this frame
};

}  // namespace glvl
