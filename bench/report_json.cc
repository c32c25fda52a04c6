#include "bench/report_json.h"

#include <cmath>
#include <limits>
#include <utility>

#include "bench/integrity_report.h"

namespace glvl::bench {
namespace {

// A number, or null where it is not finite or (`missing`) below 0.
Json Number(double value, bool missing = false) {
  if (missing || !std::isfinite(value)) return nullptr;
  return value;
}

Json SummaryJson(const Summary& s) {
  return {{"frames", s.frames},
          {"localized", s.localized},
          {"ale_m", Number(s.ale_m)},
          {"median_m", Number(s.median_m)},
          {"p90_m", Number(s.p90_m)},
          {"within_5m_pct", Number(s.within_5m_pct)},
          {"within_10m_pct", Number(s.within_10m_pct)},
          {"within_sigma_pct", Number(s.within_sigma_pct)},
          {"median_time_s", Number(s.median_time_s)},
          {"mean_time_s", Number(s.mean_time_s)}};
}

// One array per field of the per-frame records, `get` giving a record's value.
template <typename F>
Json Field(const RowResult& row, F&& get) {
  Json values = Json::array();
  for (const FrameRecord& r : row.records) values.push_back(get(r));
  return values;
}

Json FramesJson(const RowResult& row, bool integrity) {
  Json frames;
  frames["frame"] = Field(row, [](const FrameRecord& r) { return r.frame; });
  frames["success"] = Field(row, [](const FrameRecord& r) { return r.success ? 1 : 0; });
  frames["error_m"] =
      Field(row, [](const FrameRecord& r) { return Number(r.error_m, r.error_m < 0); });
  if (row.has_alt) {
    frames["error_truth_centre_m"] = Field(
        row, [](const FrameRecord& r) { return Number(r.error_alt_m, r.error_alt_m < 0); });
  }
  frames["sigma_m"] = Field(row, [](const FrameRecord& r) { return Number(r.sigma_m); });
  frames["time_s"] = Field(row, [](const FrameRecord& r) { return Number(r.time_s); });
  frames["inliers"] = Field(row, [](const FrameRecord& r) { return r.inliers; });
  frames["patches_matched"] = Field(row, [](const FrameRecord& r) { return r.candidates; });
  frames["correct_patch_rank"] = Field(row, [](const FrameRecord& r) {
    return r.correct_rank < 0 ? Json(nullptr) : Json(r.correct_rank);
  });
  frames["reason"] = Field(row, [](const FrameRecord& r) { return r.reason; });
  if (integrity) {
    frames["confidence"] =
        Field(row, [](const FrameRecord& r) { return Number(r.confidence, r.confidence < 0); });
    frames["pl_m"] = Field(row, [](const FrameRecord& r) { return Number(r.pl_m); });
    frames["rejected"] = Field(row, [](const FrameRecord& r) { return r.rejected ? 1 : 0; });
    frames["fit_error_m"] =
        Field(row, [](const FrameRecord& r) { return Number(r.fit_error_m, r.fit_error_m < 0); });
  }
  return frames;
}

Json MatcherJson(const MatcherRow& row) {
  return {{"set", row.set},
          {"method", row.method},
          {"pairs", row.pairs},
          {"matches_mean", Number(row.matches_mean)},
          {"correct_mean", Number(row.correct_mean)},
          {"precision_pct", Number(row.precision_pct)},
          {"solved_5px_pct", Number(row.solved_5px_pct)},
          {"solved_10px_pct", Number(row.solved_10px_pct)},
          {"corner_error_median_px", Number(row.corner_error_median_px)},
          {"time_median_s", Number(row.time_median_s)}};
}

Json CalibrationJson(const Calibration& calibration) {
  Json rows = Json::array();
  for (const CalibrationRow& row : calibration.rows) {
    rows.push_back(
        {{"scene", row.scene},
         {"method", row.method},
         {"fixes", row.errors.size()},
         {"uncertainty_scale", Number(row.scale)},
         {"uncertainty_floor_px", Number(row.floor)},
         {"within_sigma_pct", Number(AsRun(row))},
         {"within_sigma_pct_fit",
          row.own_model
              ? Json(nullptr)
              : Number(WithinPct(row.errors, calibration.fit_scale, calibration.fit_floor))}});
  }
  return {{"uncertainty_scale", Number(calibration.scale)},
          {"uncertainty_floor_px", Number(calibration.floor)},
          {"fit_uncertainty_scale", Number(calibration.fit_scale)},
          {"fit_uncertainty_floor_px", Number(calibration.fit_floor)},
          {"rows", rows}};
}

}  // namespace

Json RowJson(const RowResult& row) {
  Json object = {{"scene", row.scene},     {"method", row.method},
                 {"preset", row.preset},   {"frames", row.frames},
                 {"scene_frames", row.scene_frames}, {"summary", SummaryJson(row.summary)}};
  if (row.has_alt) object["summary_truth_centre"] = SummaryJson(row.summary_alt);
  object["index_build_s"] = Number(row.index_build_s);
  object["index_loaded_from_cache"] = row.index_loaded;
  object["index_file_mb"] = Number(row.index_file_mb);
  object["patches"] = row.patches;
  object["index_resolution_m"] = Number(row.index_resolution_m);
  object["map_width_px"] = row.map_width;
  object["map_height_px"] = row.map_height;
  object["map_area_km2"] = Number(row.map_area_km2);
  object["peak_rss_mb"] = Number(row.peak_rss_mb);
  object["wall_s"] = Number(row.wall_s);
  object["started"] = row.started;
  object["load_average_before"] = Number(row.load_before);
  object["load_average_after"] = Number(row.load_after);
  if (row.map_features > 0) object["map_features"] = static_cast<double>(row.map_features);
  if (!row.recall.empty()) {
    Json recall;
    for (std::size_t i = 0; i < row.recall.size(); ++i) {
      recall["at_" + std::to_string(RecallK()[i])] = Number(row.recall[i]);
    }
    object["recall_pct"] = recall;
  }
  const IntegrityStats integrity = Integrity(row);
  if (integrity.measured) {
    object["integrity"] = {{"fits", integrity.fits},
                           {"reported", integrity.reported},
                           {"availability_pct", Number(integrity.availability_pct)},
                           {"rejected_pct", Number(integrity.rejected_pct)},
                           {"false_fixes", integrity.false_fixes},
                           {"within_sigma_pct", Number(integrity.within_sigma_pct)},
                           {"within_pl_pct", Number(integrity.within_pl_pct)},
                           {"max_error_over_pl", Number(integrity.max_error_over_pl)}};
  }
  object["per_frame"] = FramesJson(row, integrity.measured);
  return object;
}

Json ReportJson(const SuiteOptions& options, const RunInfo& info, const std::vector<Scene>& scenes,
                const std::vector<RowResult>& rows, const std::vector<Target>& targets,
                const std::vector<MatcherRow>& matcher_rows, const Calibration& calibration) {
  Json root = {{"date", options.date},
               {"commit", info.commit},
               {"machine",
                {{"cpu", info.cpu},
                 {"cores", info.cores},
                 {"opencv", info.opencv},
                 {"load_average_start", Number(info.load_start)},
                 {"load_average_end", Number(info.load_end)}}},
               {"options",
                {{"quick", options.quick},
                 {"frames_per_simulated_scene", options.frames},
                 {"exhaustive_frames", options.exhaustive_frames},
                 {"scaling_frames", options.scaling_frames},
                 {"scaling_exhaustive_frames", options.scaling_exhaustive_frames}}},
               {"suite_wall_s", Number(info.wall_s)},
               {"rows_wall_s", Number(RowsWallSeconds(rows))},
               {"best_preset", BestPreset(rows)}};
  // Each array built whole, then added: ordered_json keeps its keys in a vector, so a reference
  // into it would not survive the next key.
  Json scene_json = Json::array();
  for (const Scene& scene : scenes) {
    scene_json.push_back({{"name", scene.name},
                          {"description", scene.description},
                          {"map", scene.map_label},
                          {"copies", scene.copies}});
  }
  root["scenes"] = std::move(scene_json);
  Json row_json = Json::array();
  for (const RowResult& row : rows) row_json.push_back(RowJson(row));
  root["rows"] = std::move(row_json);
  Json target_json = Json::array();
  for (const Target& t : targets) {
    target_json.push_back({{"target", t.what},
                           {"measured", t.measured},
                           {"met", t.evaluated ? Json(t.met) : Json(nullptr)},
                           {"note", t.note}});
  }
  root["targets"] = std::move(target_json);
  Json matcher_json = Json::array();
  for (const MatcherRow& row : matcher_rows) matcher_json.push_back(MatcherJson(row));
  root["matcher_table"] = std::move(matcher_json);
  root["uncertainty_calibration"] = CalibrationJson(calibration);
  return root;
}

}  // namespace glvl::bench
