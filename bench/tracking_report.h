// The benchmark's tracking section (GitHub issue 14): the tracked rows of the sequential
// scenes, each against the cold-start row on the same flights: frames within 5 m and the worst
// error after filtering, the share within sigma_m, where the positions came from, the frame rate
// and its speed-up over cold start, and on the blackout scene the frames each flight took to be
// back within 5 m after its blackout.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

struct TrackingStats {
  int frames = 0;
  double within_5m_pct = 0;  // of all frames (no position counts as not within)
  double max_error_m = 0;    // of the reported positions
  int over_10m = 0;          // reported positions more than 10 m off
  int false_fixes = 0;       // reported positions off by more than max(5 m, 3 sigma_m)
  double within_sigma_pct = 0;
  int from_map = 0, from_odometry = 0, from_predicted = 0;
  double frames_per_s = 0;  // frames over the sum of their times
  // Flights (parts) and those with at least one trusted map fix, and the share of the latter's
  // frames within 5 m: what tracking can do where the map matches at all.
  int flights = 0, matched_flights = 0;
  double matched_within_5m_pct = 0;
  // Blackout scenes: per flight (part), the frames from the blackout's end to the first one
  // within 5 m, that one included (1: the first frame after it); -1 when none was.
  std::vector<int> recovery_frames;
};

TrackingStats Tracking(const Scene& scene, const RowResult& row);

// The Markdown section (with its targets); empty without tracked rows.
std::string TrackingSection(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows);

}  // namespace glvl::bench
