// The benchmark report's JSON (RESULTS/<date>.json): every number of the run, written with
// nlohmann/json (ordered, so the keys keep the order below).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "bench/calibration.h"
#include "bench/matcher_table.h"
#include "bench/report.h"
#include "bench/targets.h"

namespace glvl::bench {

using Json = nlohmann::ordered_json;

// One row: its summary, index, machine load, recall, integrity and per-frame records.
Json RowJson(const RowResult& row);

// The whole run.
Json ReportJson(const SuiteOptions& options, const RunInfo& info, const std::vector<Scene>& scenes,
                const std::vector<RowResult>& rows, const std::vector<Target>& targets,
                const std::vector<MatcherRow>& matcher_rows, const Calibration& calibration);

}  // namespace glvl::bench
