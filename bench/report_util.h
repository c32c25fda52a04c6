// Formatting and lookups the benchmark report's parts share: numbers as its tables print them,
// a row by scene and method.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

// `value` with `precision` decimals; a percentage with one.
std::string Fmt(double value, int precision);
std::string Pct(double value);
// Seconds with three significant-ish digits: 0.123, 1.23, 12.3, 123.
std::string Seconds(double s);
// Metres: 0.12, 1.23, 12.3, 1234.
std::string Metres(double m);
// The row of (scene, method), or null.
const RowResult* FindRow(const std::vector<RowResult>& rows, const std::string& scene,
                         const std::string& method);
bool IsScaling(const Scene& scene);
// "+" after a time measured on a busy machine (load average above kBusyLoad).
std::string Busy(const RowResult& row);
// Frames with a fix, percent.
double LocalizedPct(const RowResult& row);
// The rows' wall times (RowResult::wall_s, index builds included) added up.
double RowsWallSeconds(const std::vector<RowResult>& rows);
// The library's default preset (DefaultPresetName()).
std::string DefaultPreset();

}  // namespace glvl::bench
