#include "bench/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "bench/calibration.h"
#include "bench/integrity_report.h"
#include "bench/plots.h"
#include "bench/report_json.h"
#include "bench/targets.h"
#include "bench/tracking_report.h"
#include "libglvl/util/check.h"

namespace glvl::bench {
namespace {

namespace fs = std::filesystem;

std::string LocalizationTable(const std::vector<Scene>& scenes,
                              const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "| scene | method | frames | ALE (m) | median (m) | within 5 m | localized | "
        "time median (s) | time mean (s) | speed-up vs naive (BF / FLANN) | index build (s) | "
        "peak memory (MB) | within 1 sigma |\n"
     << "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n";
  for (const Scene& scene : scenes) {
    if (IsScaling(scene)) continue;
    const RowResult* naive = FindRow(rows, scene.name, "naive-sift");
    const RowResult* naive_flann = FindRow(rows, scene.name, "naive-sift-flann");
    for (const RowResult& row : rows) {
      if (row.scene != scene.name) continue;
      const Summary& s = row.summary;
      const bool any = s.localized > 0;
      const bool is_naive = row.method.rfind("naive", 0) == 0;
      const auto speedup = [&](const RowResult* baseline) {
        return baseline ? Fmt(baseline->summary.median_time_s / s.median_time_s, 1) + "x"
                        : std::string("-");
      };
      md << "| " << scene.name << " | " << row.method << " | " << row.frames << " | "
         << (any ? Metres(s.ale_m) : "-") << " | " << (any ? Metres(s.median_m) : "-") << " | "
         << Pct(s.within_5m_pct) << " | " << Pct(LocalizedPct(row)) << " | "
         << Seconds(s.median_time_s) << Busy(row) << " | " << Seconds(s.mean_time_s) << " | "
         << (is_naive ? std::string("-") : speedup(naive) + " / " + speedup(naive_flann)) << " | "
         << Seconds(row.index_build_s) << (row.index_loaded ? "*" : "") << " | "
         << Fmt(row.peak_rss_mb, 0) << " | " << (is_naive || !any ? "-" : Pct(s.within_sigma_pct))
         << " |\n";
    }
  }
  return md.str();
}

// The title, the commit and machine, and when the rows ran.
std::string Header(const SuiteOptions& options, const RunInfo& info,
                   const std::vector<RowResult>& rows, const std::string& stem_name) {
  std::ostringstream md;
  std::string first_started = "?", last_started = "?";
  for (const RowResult& row : rows) {
    if (row.started.empty()) continue;
    if (first_started == "?" || row.started < first_started) first_started = row.started;
    if (last_started == "?" || row.started > last_started) last_started = row.started;
  }
  md << "# glvl benchmark, " << options.date << (options.quick ? " (quick)" : "") << "\n\n"
     << "Code: commit " << info.commit << ". Machine: " << info.cpu << ", " << info.cores
     << " cores, OpenCV " << info.opencv << ". " << rows.size() << " rows, started between "
     << first_started << " and " << last_started << "; their wall times add up to "
     << Fmt(RowsWallSeconds(rows) / 60, 1)
     << " min (index builds included). Other work on the machine slows the timings: a time "
        "marked + was measured while the load average exceeded "
     << Fmt(kBusyLoad, 1)
     << " (each row's load average is in the JSON). Made by `make bench` (`glvl-bench`, see "
        "bench/README.md); all numbers in `"
     << stem_name << ".json`.\n\n";
  return md.str();
}

// Each scene that has a row: its frames, map and description.
std::string ScenesSection(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "## Scenes\n\n| scene | frames | map | what |\n|---|--:|---|---|\n";
  for (const Scene& scene : scenes) {
    const RowResult* any = nullptr;
    for (const RowResult& row : rows) {
      if (row.scene == scene.name && !any) any = &row;
    }
    if (!any) continue;
    const int parts = std::max(1, any->map_parts);
    const double mpp = any->map_area_km2 > 0 && any->map_width > 0
                           ? std::sqrt(any->map_area_km2 * 1e6 / parts / any->map_width /
                                       any->map_height)
                           : 0;
    md << "| " << scene.name << " | " << any->scene_frames << " | " << scene.map_label << ", "
       << (scene.parts.empty() ? std::string() : std::to_string(scene.parts.size()) + " maps of ")
       << any->map_width << " x " << any->map_height << " px, " << Fmt(mpp, mpp < 0.5 ? 3 : 2)
       << " m/px | " << scene.description << " |\n";
  }
  return md.str();
}

// The localization table (as the paper's Table II), and brighton against both of its truths.
std::string LocalizationSection(const std::vector<Scene>& scenes,
                                const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "\n## Localization (as the paper's Table II)\n\n"
     << "Errors are geodesic distances from the fix to the frame-centre ground truth. ALE and "
        "median are over localized frames; within 5 m is of all frames (a frame without a fix is "
        "not within 5 m). Time per frame is the wall-clock time of `Localize()` (image decoding "
        "excluded), on the machine above; no position prior is ever used, the altitude comes from "
        "meta.csv or EXIF (except `sift-no-altitude`, which searches scales). Index build is "
        "`PatchIndex::build_seconds()` (for the naive baselines: SIFT over the whole map, plus the "
        "FLANN index; * = loaded from the cache, time from when it was built). Peak memory is the "
        "row's process (ru_maxrss). Within 1 sigma: share of fixes whose error is at most their "
        "sigma_m (honest: about 68%). Exhaustive rows use an evenly spaced subset of the "
        "frames.\n\n"
     << LocalizationTable(scenes, rows);

  const RowResult* brighton = FindRow(rows, "brighton", "sift");
  if (brighton && brighton->has_alt) {
    md << "\n### brighton against both truths\n\n"
       << "`truth.csv` is the camera position from EXIF GPS; `truth_centre.csv` is where the "
          "OpenDroneMap reconstruction's optical axis meets the ground, the quantity glvl "
          "estimates. The cameras are tilted 0.8-2.7 deg, so the two differ by 0.6-1.9 m.\n\n"
       << "| method | median vs truth.csv (m) | median vs truth_centre.csv (m) | ALE vs truth.csv "
          "| ALE vs truth_centre.csv | within 5 m (both) |\n|---|--:|--:|--:|--:|--:|\n";
    for (const RowResult& row : rows) {
      if (row.scene != "brighton" || !row.has_alt || row.summary.localized == 0) continue;
      md << "| " << row.method << " | " << Metres(row.summary.median_m) << " | "
         << Metres(row.summary_alt.median_m) << " | " << Metres(row.summary.ale_m) << " | "
         << Metres(row.summary_alt.ale_m) << " | " << Pct(row.summary.within_5m_pct) << " / "
         << Pct(row.summary_alt.within_5m_pct) << " |\n";
    }
  }
  return md.str();
}

// Recall@K of every row that ranks patches (as the paper's Table III).
std::string RetrievalSection(const std::vector<Scene>& scenes,
                             const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "\n## Retrieval alone (as the paper's Table III)\n\n"
     << "Recall@K: share of frames for which one of the K best patches (VLAD, cosine similarity) "
        "has a window holding the frame-centre truth (`Localizer::Retrieve`, "
        "`Patch::Contains`). Exhaustive search ranks nothing: n/a (trivially 100% at K = all "
        "patches).\n\n"
     << "| scene | method | patches | R@1 | R@5 | R@10 | R@20 |\n|---|---|--:|--:|--:|--:|--:|\n";
  for (const Scene& scene : scenes) {
    for (const RowResult& row : rows) {
      if (row.scene != scene.name || row.method.rfind("naive", 0) == 0 ||
          row.method == "sift-no-altitude") {
        continue;
      }
      md << "| " << scene.name << " | " << row.method << " | " << row.patches;
      for (std::size_t i = 0; i < RecallK().size(); ++i) {
        md << " | " << (row.recall.empty() ? "n/a" : Pct(row.recall[i]));
      }
      md << " |\n";
    }
  }
  return md.str();
}

// The scaling study's rows, when there are any.
std::string ScalingSection(const SuiteOptions& options, const std::vector<Scene>& scenes,
                           const std::vector<RowResult>& rows) {
  std::ostringstream md;
  bool any_scaling = false;
  for (const RowResult& row : rows) {
    for (const Scene& scene : scenes) any_scaling |= IsScaling(scene) && row.scene == scene.name;
  }
  if (any_scaling) {
    md << "\n## Scaling with the map area\n\n"
       << "The turku 1 m/px map, and mosaics of 2 x 2, 4 x 4 and 8 x 8 copies of it (and with "
          "--region 44 x 44, about 1,000 km^2, sift only; its peak memory is a run that loads "
          "the index when the index column is marked *): the "
          "original once, unchanged and with its own georeference, at cell (n/2, n/2), the other "
          "copies mirrored (a reflection cannot be undone by rotation-invariant features, a "
          "rotation could), rolled cyclically by a random offset and colour graded. The frames "
          "are turku-1m's (over the original copy); retrieval rows use "
       << options.scaling_frames << " of them, exhaustive rows "
       << options.scaling_exhaustive_frames
       << ". Exhaustive search matches patches in map order and stops at the first strong one, "
          "so its time depends on where the original copy lies.\n\n"
       << "| map | area (km^2) | patches | method | frames | within 5 m | localized | "
          "time median (s) | time mean (s) | index build (s) | index file (MB) | peak memory "
          "(MB) | R@5 |\n|---|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n";
    for (const Scene& scene : scenes) {
      if (!IsScaling(scene)) continue;
      for (const RowResult& row : rows) {
        if (row.scene != scene.name) continue;
        md << "| " << scene.copies << "x (" << row.map_width << " x " << row.map_height << " px) | "
           << Fmt(row.map_area_km2, 2) << " | " << row.patches << " | " << row.method << " | "
           << row.frames << " | " << Pct(row.summary.within_5m_pct) << " | "
           << Pct(LocalizedPct(row)) << " | " << Seconds(row.summary.median_time_s) << Busy(row)
           << " | " << Seconds(row.summary.mean_time_s) << " | " << Seconds(row.index_build_s)
           << (row.index_loaded ? "*" : "") << " | " << Fmt(row.index_file_mb, 0) << " | "
           << Fmt(row.peak_rss_mb, 0) << " | "
           << (row.recall.size() > 1 ? Pct(row.recall[1]) : "n/a") << " |\n";
      }
    }
  }
  return md.str();
}

// The matcher table, when it was run.
std::string MatcherSection(const std::vector<PairSet>& pair_sets,
                           const std::vector<MatcherRow>& matcher_rows) {
  std::ostringstream md;
  if (!matcher_rows.empty()) {
    md << "\n## Matching across dates (matcher level)\n\n"
       << "Each method's detector, matcher and robust homography (the preset's RANSAC; the naive "
          "baseline: OpenCV SIFT, ratio 0.8, cv::findHomography RANSAC 3 px) on image pairs of two "
          "dates or sensors with exact truth, without retrieval. As in the localizer, the first "
          "image is first scaled, and for a learned detector turned, by what altitude and compass "
          "would tell it: the truth's scale and rotation at its centre. Correct: a match whose "
          "first keypoint the truth maps within "
       << Fmt(kCorrectPx, 0)
       << " px of its second. Corner error: the mean distance between the first image's corners "
          "mapped by the fitted and by the true transform (a failed fit counts as infinite).\n\n";
    for (const PairSet& set : pair_sets) {
      md << "- `" << set.name << "`: " << set.description << "\n";
    }
    md << "\n| pairs | method | matches | correct | precision | corners <= 5 px | corners <= 10 "
          "px | median corner error (px) | time per pair (s) |\n"
          "|---|---|--:|--:|--:|--:|--:|--:|--:|\n";
    for (const MatcherRow& row : matcher_rows) {
      md << "| " << row.set << " | " << row.method << " | " << Fmt(row.matches_mean, 0) << " | "
         << Fmt(row.correct_mean, 1) << " | " << Pct(row.precision_pct) << " | "
         << Pct(row.solved_5px_pct) << " | " << Pct(row.solved_10px_pct) << " | "
         << (row.corner_error_median_px >= 1e9 ? std::string("failed")
                                                : Fmt(row.corner_error_median_px, 1))
         << " | " << Seconds(row.time_median_s) << " |\n";
    }
  }
  return md.str();
}

// The targets, met or missed, and the presets.
std::string TargetsSection(const std::vector<Target>& targets, const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "\n## Targets\n\n| target | measured | status |\n|---|---|---|\n";
  for (const Target& t : targets) {
    md << "| " << t.what << " | " << (t.evaluated ? t.measured : "not measured") << " | "
       << (!t.evaluated ? "n/a"
           : t.met      ? "met"
                        : "**missed**: " + t.note)
       << " |\n";
  }
  md << "\nBest preset (highest within 5 m on " << BestPresetScene() << ", then the fastest): `"
     << BestPreset(rows) << "`; the default preset is `" << DefaultPreset()
     << "`. The naive baseline is run twice: with exact nearest neighbours (naive-sift, "
        "cv::BFMatcher) and with approximate ones (naive-sift-flann, as in OpenCV's "
        "feature-homography tutorial).\n";
  return md.str();
}

// Links to the plots written.
std::string PlotsSection(const std::string& stem, const std::string& stem_name,
                         const std::vector<MatcherRow>& matcher_rows) {
  std::ostringstream md;
  md << "\n## Plots\n\n![error per frame](" << stem_name << "-errors.png)\n\n![time per frame vs "
     << "map area](" << stem_name << "-scaling.png)\n";
  if (!matcher_rows.empty()) {
    md << "\n![matcher level: corner error](" << stem_name << "-matchers.png)\n";
  }
  if (fs::exists(stem + "-integrity.png")) {
    md << "\n![false fixes against availability](" << stem_name << "-integrity.png)\n";
  }
  return md.str();
}

// The closing note (options.notes), when there is one.
std::string ClosingNote(const SuiteOptions& options) {
  std::ostringstream md;
  if (!options.notes.empty() && fs::exists(options.notes)) {
    std::ifstream in(options.notes);
    std::stringstream notes;
    notes << in.rdbuf();
    md << "\n## Closing note\n\n" << notes.str();
  }
  return md.str();
}

}  // namespace

std::string HeadlineTable(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  std::vector<std::string> methods = TargetPresets(rows);
  methods.push_back("naive-sift");
  methods.push_back("naive-sift-flann");
  std::ostringstream md;
  md << "| scene | method | ALE (m) | median (m) | within 5 m | localized | time per frame "
        "(median) |\n|---|---|--:|--:|--:|--:|--:|\n";
  for (const Scene& scene : scenes) {
    if (IsScaling(scene)) continue;
    for (const std::string& method : methods) {
      const RowResult* row = FindRow(rows, scene.name, method);
      if (!row) continue;
      const Summary& s = row->summary;
      const bool any = s.localized > 0;
      md << "| " << scene.name << " | "
         << (method == "naive-sift"         ? "naive OpenCV SIFT (BF)"
             : method == "naive-sift-flann" ? "naive OpenCV SIFT (FLANN)"
                                            : method)
         << " | " << (any ? Metres(s.ale_m) : "-") << " | " << (any ? Metres(s.median_m) : "-")
         << " | " << Pct(s.within_5m_pct) << " | " << Pct(LocalizedPct(*row)) << " | "
         << Seconds(s.median_time_s) << " s |\n";
    }
  }
  return md.str();
}

std::string WriteReport(const SuiteOptions& options, const RunInfo& info,
                        const std::vector<Scene>& scenes, const std::vector<RowResult>& rows,
                        const std::vector<PairSet>& pair_sets,
                        const std::vector<MatcherRow>& matcher_rows) {
  fs::create_directories(options.results);
  const std::string stem = options.results + "/" + options.date + (options.quick ? "-quick" : "");
  const std::string stem_name = fs::path(stem).filename().string();
  const std::vector<Target> targets = Targets(scenes, rows);
  const Calibration calibration = Calibrate(scenes, rows);
  {
    const std::string path = stem + ".json";
    std::ofstream json(path);
    json << ReportJson(options, info, scenes, rows, targets, matcher_rows, calibration).dump(2)
         << "\n";
    GLVL_CHECK_IO(json.good(), "cannot write '" << path << "'");
  }
  WriteErrorPlot(stem + "-errors.png", scenes, rows);
  WriteIntegrityPlot(stem + "-integrity.png", scenes, rows);
  WriteScalingPlot(stem + "-scaling.png", scenes, rows);
  WriteMatcherPlot(stem + "-matchers.png", pair_sets, matcher_rows);

  const std::string path = stem + ".md";
  std::ofstream out(path);
  out << Header(options, info, rows, stem_name) << ScenesSection(scenes, rows)
      << LocalizationSection(scenes, rows) << RetrievalSection(scenes, rows)
      << ScalingSection(options, scenes, rows) << MatcherSection(pair_sets, matcher_rows)
      << CalibrationSection(calibration) << IntegritySection(scenes, rows)
      << TrackingSection(scenes, rows) << TargetsSection(targets, rows)
      << PlotsSection(stem, stem_name, matcher_rows) << ClosingNote(options);
  GLVL_CHECK_IO(out.good(), "cannot write '" << path << "'");
  return path;
}

}  // namespace glvl::bench
