// The benchmark's outputs: <date>.md (paper-style tables, targets), <date>.json (every number)
// and the plots <date>-errors.png and <date>-scaling.png.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"
#include "bench/matcher_table.h"
#include "bench/report_util.h"

namespace glvl::bench {

// What the results say about the machine and the run.
struct RunInfo {
  std::string commit;  // git commit of the code measured ("abc1234", "+ local changes")
  std::string cpu;
  int cores = 0;
  std::string opencv;
  double wall_s = 0;  // the whole suite
  double load_start = 0, load_end = 0;
};
void Bind(Config& block, RunInfo* info);

// Number formatting shared by the report's sections: Fmt(1.234, 1) "1.2", Pct(12.34) "12.3%".
// Writes the markdown, JSON and plots into options.results and returns the markdown's path.
std::string WriteReport(const SuiteOptions& options, const RunInfo& info,
                        const std::vector<Scene>& scenes, const std::vector<RowResult>& rows,
                        const std::vector<PairSet>& pair_sets,
                        const std::vector<MatcherRow>& matcher_rows);

// The headline table (best preset and the naive baseline per scene), as in the README.
std::string HeadlineTable(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows);

}  // namespace glvl::bench
