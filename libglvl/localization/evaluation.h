// Scoring fixes against ground truth, and the summary a run reports.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/fix.h"

namespace glvl {

// Ground truth from a CSV with columns frame, lat, lon (the ground point at the frame centre,
// WGS 84). Extra columns are ignored. Throws std::invalid_argument naming file, line and column.
std::map<std::string, LatLon> ReadTruthCsv(const std::string& path);

// Where a frame's reported position comes from.
enum class FixSource {
  kNone,       // no position (no fix, or the track is lost)
  kMap,        // a map fix (cold start), or the track updated by one
  kOdometry,   // the track moved by the motion from the previous frame
  kPredicted,  // the track moved by a guess (no motion measured: a blank or unmatched frame)
  kPrior,      // the track started from the frame's position prior (a last GNSS fix)
};
// "none", "map", "odometry", "predicted", "prior": the fixes.csv `source` column.
const char* FixSourceName(FixSource source);

// One localized frame: what is reported, and the map search behind it.
struct FrameResult {
  std::string frame;
  // What is reported for the frame: the map fix itself (cold start), or the track's estimate
  // (tracking; success false when lost, the reason then says why).
  Fix fix;
  FixSource source = FixSource::kNone;
  // The frame's map search as Localizer::Localize returned it (success, rejected, reason);
  // map_searched false when tracking did not search (the track was good enough). Cold start: the
  // same as `fix`.
  bool map_searched = false;
  Fix map_fix;
  // What the track made of a map fix: "used", "track started", "gated: ..." (inconsistent with
  // the track), "track reset: ..."; empty for a cold start or without a map fix.
  std::string map_status;
  bool has_truth = false;
  double error_m = 0;       // geodesic distance fix -> truth, when both exist
  double map_error_m = -1;  // map_fix -> truth, when the map fix succeeded and the truth exists
};

struct Summary {
  int frames = 0;
  int localized = 0;
  double ale_m = 0;  // average localization error over localized frames with truth
  double median_m = 0;
  double p90_m = 0;
  double within_5m_pct = 0;  // of all frames with truth (a failed frame is not within 5 m)
  double within_10m_pct = 0;
  double within_sigma_pct = 0;  // of localized frames: error <= sigma_m (honest: about 68)
  double within_pl_pct = 0;     // of localized frames: error <= pl_m (honest: 100)
  int false_fixes = 0;          // localized frames off by more than max(5 m, 3 sigma_m)
  int rejected = 0;             // frames whose map fit the integrity check did not trust
  // Tracking: frames by the source of their position, and map fixes the track's gate refused.
  int map_fixes = 0;  // frames with a trusted map fix (reported or not)
  int from_map = 0, from_odometry = 0, from_predicted = 0;  // "prior" frames count as predicted
  int gated = 0;
  double median_time_s = 0;
  double mean_time_s = 0;
  double index_time_s = 0;

  // JSON with the keys above.
  std::string ToJson() const;
  // A small aligned table for the terminal.
  std::string ToTable() const;
};

// Fills error_m and has_truth of each result from `truth` (by frame name).
void ScoreResults(const std::map<std::string, LatLon>& truth, std::vector<FrameResult>* results);
// Summary statistics of scored results.
Summary Summarize(const std::vector<FrameResult>& results, double index_time_s);

}  // namespace glvl
