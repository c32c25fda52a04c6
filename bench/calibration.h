// The uncertainty calibration of the benchmark report: how often the fixes of each same-source
// row fall within their sigma_m, and the model (LocalizerOptions::uncertainty_scale and
// uncertainty_floor_px) that would put 68% of them there.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

// sigma_m = hypot(scale * s_cov, floor_px * r) (LocalizerOptions; r the index resolution); the fit
// looks for the scale and floor that put 68% of the errors within sigma_m, over the simulated
// scenes, whose truth is exact.
struct CalibrationError {
  double error_m, s_cov_m, resolution_m;
};

struct CalibrationRow {
  std::string scene, method;
  std::vector<CalibrationError> errors;
  double scale = 1, floor = 0;  // the model the row was made with (floor in index pixels)
  bool own_model = false;       // its preset sets its own scale or floor: not fitted
};

struct Calibration {
  double scale = 1, floor = 0;  // the default model, LocalizerOptions' (floor in index pixels)
  double fit_scale = 1, fit_floor = 0;
  std::vector<CalibrationRow> rows;
};

// The share (percent) of `errors` within sigma_m for the model (scale, floor_px).
double WithinPct(const std::vector<CalibrationError>& errors, double scale, double floor_px);
// The share of `row`'s fixes within sigma_m as the row ran, with its own model.
double AsRun(const CalibrationRow& row);
Calibration Calibrate(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows);
// The report's Markdown section.
std::string CalibrationSection(const Calibration& c);

}  // namespace glvl::bench
