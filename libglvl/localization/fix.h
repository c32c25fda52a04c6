// Fix: the localizer's answer for one frame.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace glvl {

// What a fix rests on: the measures an integrity check weighs before trusting it. Each is
// computed from the chosen homography and the other fits tried for the frame; none is a
// probability by itself.
struct FixEvidence {
  // A-contrario significance of the refined homography over all tentative matches
  // (HomographyLog10Nfa, over the patch's area): below 0 meaningful, the lower the less a chance
  // alignment explains it.
  double log10_nfa = 0;
  double inlier_ratio = 0;   // inliers / tentative matches
  // Area of the inliers' convex hull in the frame over the frame's area, in [0, 1]: inliers
  // bunched in a corner constrain the frame centre poorly.
  double inlier_spread = 0;
  // Ratio of the singular values of the homography's Jacobian at the frame centre (>= 1; a nadir
  // view of flat ground about 1).
  double anisotropy = 1;
  // The ground scale the homography implies over the one from altitude and focal length; 0 when
  // they are not known.
  double scale_ratio = 0;
  // The most inliers of another fit (the same matcher, any candidate, turn or scale) that puts
  // the frame centre more than kRunnerUpDistanceM from this fix; 0 when none did.
  int runner_up_inliers = 0;
  // With screening (LocalizerOptions::screen_keep), the screen's inliers at this fix's place
  // (within kRunnerUpDistanceM; 0 when the screen found none there) and its most inliers
  // elsewhere.
  int screen_inliers = 0;
  int screen_runner_up_inliers = 0;

  static constexpr double kRunnerUpDistanceM = 10;
};

struct Fix {
  // False when there is no position; `reason` then says why ("blank frame", "no candidate
  // patch gave 12 inliers (best: 7 in patch 3)", "not trusted: confidence 0.41 < 0.90 ...").
  // An expected outcome, not an error. When the integrity check rejected a fit (`rejected`),
  // the fields below still describe it, for diagnostics and the benchmark; never use them as a
  // position.
  bool success = false;
  bool rejected = false;
  std::string reason;

  // WGS 84 position of the ground point at the frame centre (the principal point), degrees.
  double lat = 0;
  double lon = 0;
  // Camera heading: the direction of the image's up edge, degrees clockwise from north, [0, 360).
  double heading_deg = 0;
  // 1-sigma position uncertainty: the radius in metres within which the true position lies with
  // 68% probability: the refined homography's covariance (calibrated) and the map's accuracy
  // (LocalizerOptions, integrity.h).
  double sigma_m = 0;
  // Protection level: the radius the error exceeds with probability at most
  // IntegrityOptions::risk (1e-3 by default; ProtectionLevel()).
  double pl_m = 0;
  // Probability that the fix is within 5 m of the truth, from its evidence
  // (ConfidenceModel); fixes below IntegrityOptions::min_confidence are rejected.
  double confidence = 0;

  int inliers = 0;             // homography inliers of the chosen patch
  int matches = 0;             // tentative matches with that patch
  int patch = -1;              // index of the chosen patch in the PatchIndex
  double retrieval_score = 0;  // its global-descriptor similarity (0 for exhaustive retrieval)
  int candidates_tried = 0;    // patches matched before deciding
  double frame_mpp = 0;        // ground metres per frame pixel the match implies
  FixEvidence evidence;        // on success
  cv::Matx33d map_from_frame = cv::Matx33d::eye();  // frame pixels -> map pixels
  double time_s = 0;                                // wall-clock seconds spent on this frame

  // This fix made a failure with `reason` after `seconds`; returns it, so that a localizer can
  // `return fix.Fail("blank frame", timer.Seconds());`.
  Fix& Fail(const std::string& why, double seconds) {
    success = false;
    reason = why;
    time_s = seconds;
    return *this;
  }
};

}  // namespace glvl
