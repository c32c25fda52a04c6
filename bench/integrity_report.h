// The benchmark's integrity section (GitHub issue 13): per row, how many fits were reported,
// how many of those were false (error > max(5 m, 3 sigma)), the share within sigma_m and within
// pl_m; per scene class the share within sigma_m; and the false-fix rate against availability as
// the confidence threshold moves (a table and <date>-integrity.png).
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

// One row's integrity figures (rows cached before integrity was recorded: measured false).
struct IntegrityStats {
  bool measured = false;
  int frames = 0;
  int fits = 0;      // reported and rejected
  int reported = 0;  // fixes
  int false_fixes = 0;        // reported, error > max(5 m, 3 sigma_m)
  double within_sigma_pct = 0;  // of reported
  double within_pl_pct = 0;     // of reported
  double max_error_over_pl = 0;
  double availability_pct = 0;  // reported / frames
  double rejected_pct = 0;      // rejected / frames: the availability the check cost
};

// The error integrity is judged by: against the frame-centre truth (brighton: truth_centre.csv).
double IntegrityError(const RowResult& row, const FrameRecord& record);
IntegrityStats Integrity(const RowResult& row);

// The Markdown section; empty when no row recorded integrity (all cached before it).
std::string IntegritySection(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows);
// False-fix rate against availability of the default preset, one curve per scene class.
void WriteIntegrityPlot(const std::string& path, const std::vector<Scene>& scenes,
                        const std::vector<RowResult>& rows);

}  // namespace glvl::bench
