#include "bench/report_util.h"

#include <algorithm>
#include <cstdio>

#include "libglvl/localization/presets.h"

namespace glvl::bench {

std::string Fmt(double value, int precision) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", precision, value);
  return buffer;
}

std::string Pct(double value) { return Fmt(value, 1) + "%"; }

std::string Seconds(double s) {
  if (s < 1) return Fmt(s, 3);
  if (s < 10) return Fmt(s, 2);
  if (s < 100) return Fmt(s, 1);
  return Fmt(s, 0);
}

std::string Metres(double m) {
  if (m < 10) return Fmt(m, 2);
  if (m < 100) return Fmt(m, 1);
  return Fmt(m, 0);
}

const RowResult* FindRow(const std::vector<RowResult>& rows, const std::string& scene,
                         const std::string& method) {
  for (const RowResult& row : rows) {
    if (row.scene == scene && row.method == method) return &row;
  }
  return nullptr;
}

bool IsScaling(const Scene& scene) { return scene.copies > 0; }

std::string Busy(const RowResult& row) {
  return std::max(row.load_before, row.load_after) > kBusyLoad ? "+" : "";
}

double LocalizedPct(const RowResult& row) {
  return row.summary.frames ? 100.0 * row.summary.localized / row.summary.frames : 0;
}

double RowsWallSeconds(const std::vector<RowResult>& rows) {
  double seconds = 0;
  for (const RowResult& row : rows) seconds += row.wall_s;
  return seconds;
}

std::string DefaultPreset() { return DefaultPresetName(); }

}  // namespace glvl::bench
