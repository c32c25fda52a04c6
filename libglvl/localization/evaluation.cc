#include "libglvl/localization/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "libglvl/localization/integrity.h"
#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"

namespace glvl {
namespace {

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const double position = q * (values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(position));
  const std::size_t high = std::min(values.size() - 1, low + 1);
  return values[low] + (position - low) * (values[high] - values[low]);
}

double Mean(const std::vector<double>& values) {
  return values.empty() ? 0 : std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

}  // namespace

std::map<std::string, LatLon> ReadTruthCsv(const std::string& path) {
  const CsvTable table = CsvTable::Read(path);
  const int frame = table.Column({"frame", "filename", "name"});
  const int lat = table.Column({"lat", "latitude"});
  const int lon = table.Column({"lon", "lng", "longitude"});
  std::map<std::string, LatLon> truth;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const LatLon position{table.Number(row, lat), table.Number(row, lon)};
    GLVL_CHECK_ARG(
        std::abs(position.lat) <= 90 && std::abs(position.lon) <= 180,
        path << ":" << table.Line(row) << ": " << position << " is not a WGS 84 position");
    truth[table.Text(row, frame)] = position;
  }
  return truth;
}

const char* FixSourceName(FixSource source) {
  switch (source) {
    case FixSource::kMap:
      return "map";
    case FixSource::kOdometry:
      return "odometry";
    case FixSource::kPredicted:
      return "predicted";
    case FixSource::kPrior:
      return "prior";
    case FixSource::kNone:
      break;
  }
  return "none";
}

void ScoreResults(const std::map<std::string, LatLon>& truth, std::vector<FrameResult>* results) {
  for (FrameResult& result : *results) {
    const auto it = truth.find(result.frame);
    result.has_truth = it != truth.end();
    result.error_m = result.has_truth && result.fix.success
                         ? GeodesicDistance({result.fix.lat, result.fix.lon}, it->second)
                         : 0;
    result.map_error_m =
        result.has_truth && result.map_fix.success
            ? GeodesicDistance({result.map_fix.lat, result.map_fix.lon}, it->second)
            : -1;
  }
}

Summary Summarize(const std::vector<FrameResult>& results, double index_time_s) {
  Summary summary;
  summary.frames = static_cast<int>(results.size());
  summary.index_time_s = index_time_s;
  std::vector<double> errors, times;
  int with_truth = 0, within5 = 0, within10 = 0, within_sigma = 0, within_pl = 0;
  for (const FrameResult& result : results) {
    times.push_back(result.fix.time_s);
    if (result.fix.success) ++summary.localized;
    if (result.map_fix.rejected) ++summary.rejected;
    summary.map_fixes += result.map_fix.success;
    summary.from_map += result.source == FixSource::kMap;
    summary.from_odometry += result.source == FixSource::kOdometry;
    summary.from_predicted +=
        result.source == FixSource::kPredicted || result.source == FixSource::kPrior;
    summary.gated += result.map_status.rfind("gated", 0) == 0;
    if (!result.has_truth) continue;
    ++with_truth;
    if (!result.fix.success) continue;
    errors.push_back(result.error_m);
    within5 += result.error_m <= 5;
    within10 += result.error_m <= 10;
    within_sigma += result.error_m <= result.fix.sigma_m;
    within_pl += result.error_m <= result.fix.pl_m;
    summary.false_fixes += IsFalseFix(result.error_m, result.fix.sigma_m);
  }
  summary.ale_m = Mean(errors);
  summary.median_m = Percentile(errors, 0.5);
  summary.p90_m = Percentile(errors, 0.9);
  summary.within_5m_pct = with_truth ? 100.0 * within5 / with_truth : 0;
  summary.within_10m_pct = with_truth ? 100.0 * within10 / with_truth : 0;
  summary.within_sigma_pct = errors.empty() ? 0 : 100.0 * within_sigma / errors.size();
  summary.within_pl_pct = errors.empty() ? 0 : 100.0 * within_pl / errors.size();
  summary.median_time_s = Percentile(times, 0.5);
  summary.mean_time_s = Mean(times);
  return summary;
}

std::string Summary::ToJson() const {
  char buffer[1024];
  std::snprintf(
      buffer, sizeof(buffer),
      "{\n  \"frames\": %d,\n  \"localized\": %d,\n  \"ale_m\": %.4f,\n"
      "  \"median_m\": %.4f,\n  \"p90_m\": %.4f,\n  \"within_5m_pct\": %.2f,\n"
      "  \"within_10m_pct\": %.2f,\n  \"within_sigma_pct\": %.2f,\n  \"within_pl_pct\": %.2f,\n"
      "  \"false_fixes\": %d,\n  \"rejected\": %d,\n  \"map_fixes\": %d,\n"
      "  \"from_map\": %d,\n  \"from_odometry\": %d,\n  \"from_predicted\": %d,\n"
      "  \"gated\": %d,\n"
      "  \"median_time_s\": %.4f,\n  \"mean_time_s\": %.4f,\n  \"index_time_s\": %.3f\n}\n",
      frames, localized, ale_m, median_m, p90_m, within_5m_pct, within_10m_pct, within_sigma_pct,
      within_pl_pct, false_fixes, rejected, map_fixes, from_map, from_odometry, from_predicted,
      gated, median_time_s, mean_time_s, index_time_s);
  return buffer;
}

std::string Summary::ToTable() const {
  char buffer[1024];
  std::snprintf(buffer, sizeof(buffer),
                "frames            %d\n"
                "localized         %d (%.1f%%), %d more not trusted (confidence)\n"
                "ALE               %.2f m\n"
                "median error      %.2f m\n"
                "p90 error         %.2f m\n"
                "within 5 m        %.1f%%\n"
                "within 10 m       %.1f%%\n"
                "within 1 sigma    %.1f%% (honest uncertainty: about 68%%)\n"
                "within pl_m       %.1f%% (honest: 100%%)\n"
                "false fixes       %d (error > max(5 m, 3 sigma))\n"
                "sources           %d map, %d odometry, %d predicted; %d map fixes, %d gated\n"
                "time per frame    %.3f s median, %.3f s mean\n"
                "index build       %.2f s\n",
                frames, localized, frames ? 100.0 * localized / frames : 0.0, rejected, ale_m,
                median_m, p90_m, within_5m_pct, within_10m_pct, within_sigma_pct, within_pl_pct,
                false_fixes, from_map, from_odometry, from_predicted, map_fixes, gated,
                median_time_s, mean_time_s, index_time_s);
  return buffer;
}

}  // namespace glvl
