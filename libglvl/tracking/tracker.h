// Tracker: localizes the frames of a flight in order, keeping a track between map fixes.
//
// Cold start (Localizer::Localize) treats every frame as the first. A flight is a sequence: a
// frame overlaps the one before by 80-95% and matches it easily (FrameOdometry) even where it
// matches the map of another date poorly. For each frame the tracker
//   0. starts the track, before any map fix, from a tight position prior (start_from_prior);
//   1. measures the motion from the previous frame and chains it onto that frame's frame -> map
//      homography, which puts the motion in metres on the ground (its scale held to the
//      altitudes' ratio when both frames have one, and to the altitude's own after a map fix more
//      than 10% off it; its heading pulled towards the compass's); the filter (TrackFilter) moves
//      by it, or, with no motion measured (a blank or unmatched frame), by the last velocity
//      turned by the compass's change since (FrameMeta::yaw_deg), with an uncertainty that grows
//      linearly with the frames coasted;
//   2. searches the map when the track needs it (every map_interval frames, twice as often while
//      its sigma exceeds search_sigma_m, after a frame without motion; while it has no track on
//      every frame, backing off to every map_interval-th after repeated failures), only around
//      the track (a position prior: Localizer's prior circle, and FrameInput::local_search);
//   3. weighs a trusted map fix against the track: the squared Mahalanobis distance against the
//      chi-square gate at gate_risk; inside, the Kalman update; outside, the fix is "gated" and
//      reported as such, and max_gated trusted fixes in a row outside the gate reset the track to
//      the last of them (the track, not the map, was wrong);
//   4. reports the filtered estimate with its sigma and its source (map, odometry, predicted,
//      prior).
// The filter works in the map's frame: half the variance of the map's own accuracy
// (map.accuracy_m) is taken as an offset shared by every fix on that map, left out of the fixes'
// sigmas there (fusing two fixes does not halve it) and added back to the sigma reported.
// A track whose sigma exceeds lost_sigma_m is lost: no position is reported, and the search
// radius around the last estimate doubles every frame until it covers the map; the first trusted
// map fix starts the track again (re-localization).
//
//   Tracker tracker(localizer, TrackingOptions::FromConfig(config));
//   for (...) FrameResult result = tracker.Track(image, frame);  // frames in flight order
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "libglvl/localization/evaluation.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/tracking/frame_odometry.h"
#include "libglvl/util/config.h"

namespace glvl {

struct TrackingOptions {
  // Localize a flight's frames as a track (LocalizeFlight). False: every frame cold, as for an
  // unordered set of photos (glvl-localize run --no-tracking).
  bool enabled = true;
  // While tracked, search the map every this many frames (1: every frame), every half as many
  // while the track's sigma exceeds search_sigma_m (metres).
  int map_interval = 5;
  double search_sigma_m = 3;
  // The probability that the gate refuses a right map fix (both sigmas honest): the gate is the
  // chi-square quantile with 2 degrees of freedom, -2 ln(gate_risk). In (0, 0.5).
  double gate_risk = 1e-3;
  // This many trusted map fixes in a row outside the gate reset the track to the last one. >= 1.
  int max_gated = 3;
  // Odometry's error (68% radius): odometry_noise times the distance flown since the map fix
  // the chain rests on (the scale and turn errors of that fix's homography carry into every
  // step since, so they add up linearly), plus odometry_floor_m per step (pixel noise).
  double odometry_noise = 0.08;
  double odometry_floor_m = 0.2;
  // A frame without measured motion repeats the last velocity; the velocity's error, coast_noise
  // times its length plus coast_floor_m per frame, adds up linearly over the frames coasted.
  double coast_noise = 0.3;
  double coast_floor_m = 1.0;
  // Past this sigma (metres) the track is lost: frames get no position until a map fix.
  double lost_sigma_m = 50;
  // The smallest prior radius of a search around the track (metres): patches reaching within it
  // are matched.
  double min_search_radius_m = 30;
  // While tracked, search as FrameInput::local_search: at the chain's heading only, with the
  // cheap matcher (10 times faster on the benchmark's cross-date flights, and more fixes).
  // False: every search as a cold one, within the prior circle.
  bool local_search = true;
  // A local search's fit is trusted only with at least this many inliers. Its matches are the
  // cheap matcher's (nearest neighbours over all the features), while the confidence model was
  // fitted on the matcher proper's: on the benchmark's cross-date flights (2026-12-22) the local
  // fits with fewer than 15 inliers were the four least accurate (4.3-10.4 m off, at confidence
  // 0.92-0.97; the worst a false fix the track then rested on), those with 20 or more within
  // 5.3 m. 0: no such bar.
  int local_min_inliers = 20;
  // Start the track from a frame's position prior (a last GNSS fix: --prior, meta.csv's
  // prior_* columns) when its sigma (radius / 3) is at most lost_sigma_m and the frame has an
  // altitude, a camera (or EXIF focal length) and a heading: the first frames then get the
  // prior's position and the motion from it ("prior", then "odometry") before any map fix, and
  // the first map search is a local one around it. The chain's scale then rests on the altitude
  // and its turn on the compass, so its drift is dead_reckoning_noise times the distance flown
  // (instead of odometry_noise) until the first map fix.
  bool start_from_prior = true;
  double dead_reckoning_noise = 0.15;
  // The compass (FrameMeta::yaw_deg) holds the chain's heading: a Kalman filter of the chain's
  // heading error, which starts at map_heading_sigma_deg after a map fix (the heading of a fit
  // to a map of another date is off by several degrees), grows a little with each step, and is
  // pulled towards each compass reading of compass_sigma_deg (0: the compass is not used). A
  // reading more than compass_gate_deg from the chain is ignored (a DJI gimbal yaw can read the
  // reverse of the image's up).
  double compass_sigma_deg = 5;
  double compass_gate_deg = 30;
  double map_heading_sigma_deg = 4;
  // The frame-to-frame motion (`odometry` block).
  OdometryOptions odometry;

  bool IsValid(std::string* error) const;
  // Reads the `tracking` block of a full config (the defaults of absent keys written back).
  // Throws std::invalid_argument naming a bad key or value.
  static TrackingOptions FromConfig(Config& config);
};
// The `tracking` block's fields (libglvl/util/options.h).
void Bind(Config& block, TrackingOptions* o);

class Tracker {
 public:
  // Tracks frames on `localizer`'s map; the localizer must outlive the tracker.
  Tracker(const Localizer& localizer, const TrackingOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Localizes the next frame of the flight (8-bit gray or BGR, and what is known about it).
  // Never throws for a bad frame (as Localize). The result's `fix` is the track's estimate.
  FrameResult Track(const cv::Mat& image, const FrameInput& frame);
  // True when the track exists and is not lost.
  bool tracking() const;
  // Forgets the track and the previous frame (a new flight).
  void Reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
