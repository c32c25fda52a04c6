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

// One localized frame for the summary.
struct FrameResult {
  std::string frame;
  Fix fix;
  bool has_truth = false;
  double error_m = 0;  // geodesic distance fix -> truth, when both exist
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
  int rejected = 0;             // frames whose fit the integrity check did not trust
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
