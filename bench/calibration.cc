#include "bench/calibration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "bench/report_util.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/util/config.h"

namespace glvl::bench {

double WithinPct(const std::vector<CalibrationError>& errors, double scale, double floor_px) {
  if (errors.empty()) return 0;
  int within = 0;
  for (const CalibrationError& e : errors) {
    within += e.error_m <= std::hypot(scale * e.s_cov_m, floor_px * e.resolution_m);
  }
  return 100.0 * within / errors.size();
}

double AsRun(const CalibrationRow& row) { return WithinPct(row.errors, row.scale, row.floor); }

Calibration Calibrate(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  Calibration calibration;
  const LocalizerOptions defaults;
  calibration.scale = defaults.uncertainty_scale;
  calibration.floor = defaults.uncertainty_floor_px;
  for (const RowResult& row : rows) {
    const auto scene = std::find_if(scenes.begin(), scenes.end(),
                                    [&](const Scene& s) { return s.name == row.scene; });
    // Same-source scenes only: their map is exact (map accuracy 0), so sigma_m is the fit's.
    if (scene == scenes.end() || scene->map_accuracy_m != 0 || IsScaling(*scene) ||
        row.preset.empty() ||
        row.method == "sift-no-altitude" || row.uncertainty_scale <= 0) {
      continue;
    }
    CalibrationRow entry{row.scene,
                         row.method,
                         {},
                         row.uncertainty_scale,
                         row.uncertainty_floor_px,
                         row.uncertainty_scale != calibration.scale ||
                             row.uncertainty_floor_px != calibration.floor};
    for (const FrameRecord& r : row.records) {
      if (!r.success || r.error_m < 0) continue;
      // The covariance part of sigma_m, from the model the row was made with.
      const double floor = row.uncertainty_floor_px * row.index_resolution_m;
      const double s_cov =
          std::sqrt(std::max(0.0, r.sigma_m * r.sigma_m - floor * floor)) / row.uncertainty_scale;
      entry.errors.push_back({r.error_m, s_cov, row.index_resolution_m});
    }
    if (!entry.errors.empty()) calibration.rows.push_back(entry);
  }
  // The fit of the default model uses the rows made with it that have at least kMinFitFixes
  // fixes: a share over a handful of fixes says little (the learned rows that rarely localize).
  constexpr std::size_t kMinFitFixes = 20;
  std::vector<CalibrationRow> fitted;
  for (const CalibrationRow& row : calibration.rows) {
    if (row.errors.size() >= kMinFitFixes && !row.own_model) fitted.push_back(row);
  }
  std::vector<CalibrationError> all;
  for (const CalibrationRow& row : fitted)
    all.insert(all.end(), row.errors.begin(), row.errors.end());
  double best = std::numeric_limits<double>::infinity();
  for (int a = 2; a <= 16; ++a) {     // scale 0.5 ... 4 in steps of 0.25
    for (int f = 0; f <= 100; ++f) {  // floor 0 ... 1 index pixel in steps of 0.01
      const double scale = a * 0.25, floor = f * 0.01;
      // The share over all fixes counts 4 times the mean of the rows'.
      double cost = 4 * std::pow(WithinPct(all, scale, floor) - 68, 2);
      for (const CalibrationRow& row : fitted) {
        cost += std::pow(WithinPct(row.errors, scale, floor) - 68, 2) / fitted.size();
      }
      if (cost < best) {
        best = cost;
        calibration.fit_scale = scale;
        calibration.fit_floor = floor;
      }
    }
  }
  return calibration;
}

std::string CalibrationSection(const Calibration& c) {
  if (c.rows.empty()) return "";
  std::vector<CalibrationError> default_model;
  std::size_t fixes = 0;
  double within = 0;  // fixes within sigma_m as the rows ran
  for (const CalibrationRow& row : c.rows) {
    fixes += row.errors.size();
    within += AsRun(row) / 100 * row.errors.size();
    if (!row.own_model) {
      default_model.insert(default_model.end(), row.errors.begin(), row.errors.end());
    }
  }
  std::ostringstream md;
  md << "\n## Uncertainty calibration\n\n"
     << "`sigma_m = hypot(uncertainty_scale * s_cov, uncertainty_floor_px * r)`, s_cov the 68% "
        "radius of the refined homography's covariance at the frame centre, r the index "
        "resolution. Share of fixes within sigma_m on the same-source scenes (exact truth, map "
        "accuracy 0), as "
        "each row ran (the default model: scale "
     << Fmt(c.scale, 2) << ", floor " << Fmt(c.floor, 2)
     << " px; a preset may set its own, shown after its name), and with the default-model values "
        "that fit 68% best over the default-model rows with at least 20 fixes (scale "
     << Fmt(c.fit_scale, 2) << ", floor " << Fmt(c.fit_floor, 2)
     << " px; rows with their own model are not fitted):\n\n"
     << "| scene | method | fixes | within sigma | within sigma (fit) |\n|---|---|--:|--:|--:|\n";
  for (const CalibrationRow& row : c.rows) {
    md << "| " << row.scene << " | " << row.method
       << (row.own_model ? " (scale " + Fmt(row.scale, 2) + ", floor " + Fmt(row.floor, 2) + " px)"
                         : std::string())
       << " | " << row.errors.size() << " | " << Pct(AsRun(row)) << " | "
       << (row.own_model ? std::string("-") : Pct(WithinPct(row.errors, c.fit_scale, c.fit_floor)))
       << " |\n";
  }
  md << "| all | | " << fixes << " | " << Pct(100.0 * within / fixes) << " | "
     << Pct(WithinPct(default_model, c.fit_scale, c.fit_floor)) << " (default-model rows) |\n";
  return md.str();
}

}  // namespace glvl::bench
