// The benchmark report's plots (PNG, drawn with OpenCV): errors per frame, time against map
// area, the matcher table's corner errors.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"
#include "bench/matcher_table.h"

namespace glvl::bench {

void WriteErrorPlot(const std::string& path, const std::vector<Scene>& scenes,
                    const std::vector<RowResult>& rows);
void WriteScalingPlot(const std::string& path, const std::vector<Scene>& scenes,
                      const std::vector<RowResult>& rows);
void WriteMatcherPlot(const std::string& path, const std::vector<PairSet>& sets,
                      const std::vector<MatcherRow>& rows);

}  // namespace glvl::bench
