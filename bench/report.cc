#include "bench/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "bench/integrity_report.h"
#include "bench/tracking_report.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/strings.h"

namespace glvl::bench {

std::string Fmt(double value, int precision) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", precision, value);
  return buffer;
}

std::string Pct(double value) { return Fmt(value, 1) + "%"; }

namespace {

namespace fs = std::filesystem;

// Seconds with three significant-ish digits: 0.123, 1.23, 12.3, 123.
std::string Seconds(double s) {
  if (s < 1) return Fmt(s, 3);
  if (s < 10) return Fmt(s, 2);
  if (s < 100) return Fmt(s, 1);
  return Fmt(s, 0);
}

// Metres: 0.12, 1.23, 12.3, 1234.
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

// "+" after a time measured on a busy machine.
std::string Busy(const RowResult& row) {
  return std::max(row.load_before, row.load_after) > kBusyLoad ? "+" : "";
}

double LocalizedPct(const RowResult& row) {
  return row.summary.frames ? 100.0 * row.summary.localized / row.summary.frames : 0;
}

// ---- JSON ---------------------------------------------------------------------------------------

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

// A JSON object written key by key, one per line at `indent`.
class JsonObject {
 public:
  explicit JsonObject(int indent = 0) : indent_(indent) {}
  JsonObject& Raw(const std::string& key, const std::string& json) {
    items_.push_back(JsonString(key) + ": " + json);
    return *this;
  }
  JsonObject& Num(const std::string& key, double value) { return Raw(key, JsonNumber(value)); }
  JsonObject& Str(const std::string& key, const std::string& value) {
    return Raw(key, JsonString(value));
  }
  JsonObject& Bool(const std::string& key, bool value) {
    return Raw(key, value ? "true" : "false");
  }
  std::string ToString() const {
    const std::string pad(indent_ + 2, ' ');
    std::string out = "{\n";
    for (std::size_t i = 0; i < items_.size(); ++i) {
      out += pad + items_[i] + (i + 1 < items_.size() ? ",\n" : "\n");
    }
    return out + std::string(indent_, ' ') + "}";
  }

 private:
  int indent_;
  std::vector<std::string> items_;
};

template <typename T, typename F>
std::string JsonArray(const std::vector<T>& values, F&& to_json) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + to_json(values[i]);
  return out + "]";
}

// Already written JSON values as an array, one per line at `indent` + 2, the bracket at `indent`.
std::string JsonLines(const std::vector<std::string>& items, int indent) {
  const std::string pad(indent + 2, ' ');
  std::string out = "[\n";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ",\n" : "") + pad + items[i];
  return out + "\n" + std::string(indent, ' ') + "]";
}

std::string SummaryJson(const Summary& s, int indent) {
  return JsonObject(indent)
      .Num("frames", s.frames)
      .Num("localized", s.localized)
      .Num("ale_m", s.ale_m)
      .Num("median_m", s.median_m)
      .Num("p90_m", s.p90_m)
      .Num("within_5m_pct", s.within_5m_pct)
      .Num("within_10m_pct", s.within_10m_pct)
      .Num("within_sigma_pct", s.within_sigma_pct)
      .Num("median_time_s", s.median_time_s)
      .Num("mean_time_s", s.mean_time_s)
      .ToString();
}

std::string RowJson(const RowResult& row) {
  JsonObject object(4);
  object.Str("scene", row.scene)
      .Str("method", row.method)
      .Str("preset", row.preset)
      .Num("frames", row.frames)
      .Num("scene_frames", row.scene_frames)
      .Raw("summary", SummaryJson(row.summary, 4));
  if (row.has_alt) object.Raw("summary_truth_centre", SummaryJson(row.summary_alt, 4));
  object.Num("index_build_s", row.index_build_s)
      .Bool("index_loaded_from_cache", row.index_loaded)
      .Num("index_file_mb", row.index_file_mb)
      .Num("patches", row.patches)
      .Num("index_resolution_m", row.index_resolution_m)
      .Num("map_width_px", row.map_width)
      .Num("map_height_px", row.map_height)
      .Num("map_area_km2", row.map_area_km2)
      .Num("peak_rss_mb", row.peak_rss_mb)
      .Num("wall_s", row.wall_s)
      .Str("started", row.started)
      .Num("load_average_before", row.load_before)
      .Num("load_average_after", row.load_after);
  if (row.map_features > 0) object.Num("map_features", static_cast<double>(row.map_features));
  if (!row.recall.empty()) {
    JsonObject recall(4);
    for (std::size_t i = 0; i < row.recall.size(); ++i) {
      recall.Num("at_" + std::to_string(RecallK()[i]), row.recall[i]);
    }
    object.Raw("recall_pct", recall.ToString());
  }
  const auto field = [&row](auto get) {
    std::vector<std::string> values;
    for (const FrameRecord& r : row.records) values.push_back(get(r));
    return JsonArray(values, [](const std::string& s) { return s; });
  };
  JsonObject frames(4);
  frames.Raw("frame", field([](const FrameRecord& r) { return JsonString(r.frame); }))
      .Raw("success",
           field([](const FrameRecord& r) { return std::string(r.success ? "1" : "0"); }))
      .Raw("error_m", field([](const FrameRecord& r) {
             return r.error_m < 0 ? std::string("null") : JsonNumber(r.error_m);
           }));
  if (row.has_alt) {
    frames.Raw("error_truth_centre_m", field([](const FrameRecord& r) {
                 return r.error_alt_m < 0 ? std::string("null") : JsonNumber(r.error_alt_m);
               }));
  }
  frames.Raw("sigma_m", field([](const FrameRecord& r) { return JsonNumber(r.sigma_m); }))
      .Raw("time_s", field([](const FrameRecord& r) { return JsonNumber(r.time_s); }))
      .Raw("inliers", field([](const FrameRecord& r) { return JsonNumber(r.inliers); }))
      .Raw("patches_matched", field([](const FrameRecord& r) { return JsonNumber(r.candidates); }))
      .Raw("correct_patch_rank", field([](const FrameRecord& r) {
             return r.correct_rank < 0 ? std::string("null") : JsonNumber(r.correct_rank);
           }))
      .Raw("reason", field([](const FrameRecord& r) { return JsonString(r.reason); }));
  const IntegrityStats integrity = Integrity(row);
  if (integrity.measured) {
    frames
        .Raw("confidence", field([](const FrameRecord& r) {
               return r.confidence < 0 ? std::string("null") : JsonNumber(r.confidence);
             }))
        .Raw("pl_m", field([](const FrameRecord& r) { return JsonNumber(r.pl_m); }))
        .Raw("rejected",
             field([](const FrameRecord& r) { return std::string(r.rejected ? "1" : "0"); }))
        .Raw("fit_error_m", field([](const FrameRecord& r) {
               return r.fit_error_m < 0 ? std::string("null") : JsonNumber(r.fit_error_m);
             }));
    object.Raw("integrity", JsonObject(4)
                                .Num("fits", integrity.fits)
                                .Num("reported", integrity.reported)
                                .Num("availability_pct", integrity.availability_pct)
                                .Num("rejected_pct", integrity.rejected_pct)
                                .Num("false_fixes", integrity.false_fixes)
                                .Num("within_sigma_pct", integrity.within_sigma_pct)
                                .Num("within_pl_pct", integrity.within_pl_pct)
                                .Num("max_error_over_pl", integrity.max_error_over_pl)
                                .ToString());
  }
  object.Raw("per_frame", frames.ToString());
  return object.ToString();
}

// ---- targets ------------------------------------------------------------------------------------

struct Target {
  std::string what;
  std::string measured;
  bool evaluated = false;
  bool met = false;
  std::string note;  // by how much it is missed
};

std::string DefaultPreset() { return DefaultPresetName(); }

// The preset with the highest within-5 m share on turku-native, then the fastest.
std::string BestPreset(const std::vector<RowResult>& rows) {
  const RowResult* best = nullptr;
  for (const char* preset : {"sift", "orb", "sift-exhaustive", "orb-exhaustive"}) {
    const RowResult* row = FindRow(rows, "turku-native", preset);
    if (!row) continue;
    if (!best || row->summary.within_5m_pct > best->summary.within_5m_pct ||
        (row->summary.within_5m_pct == best->summary.within_5m_pct &&
         row->summary.median_time_s < best->summary.median_time_s)) {
      best = row;
    }
  }
  return best ? best->method : "sift";
}

std::string Missed(double measured, double target, const std::string& unit, bool upper) {
  const double by = upper ? measured - target : target - measured;
  return "missed by " + Fmt(by, unit == "s" ? 3 : 2) + " " + unit + " (" +
         Fmt(100.0 * by / target, 0) + "% of the target)";
}

// The presets the preset-dependent targets are evaluated for: the best one and the default.
std::vector<std::string> TargetPresets(const std::vector<RowResult>& rows) {
  const std::string best = BestPreset(rows);
  if (best == DefaultPreset()) return {best};
  return {best, DefaultPreset()};
}

std::string Label(const std::string& preset, const std::vector<RowResult>& rows) {
  std::string label = preset;
  if (preset == BestPreset(rows)) label += ", best";
  if (preset == DefaultPreset()) label += ", default";
  return label;
}

// The method that runs `preset` without the heading in meta.csv ("<preset>-no-heading"); the
// preset itself when there is none (a rotation-invariant one: the heading changes nothing).
std::string NoHeadingMethod(const std::string& preset) {
  for (const Method& method : Methods()) {
    if (method.preset == preset && !method.heading && method.overrides.empty()) return method.name;
  }
  return preset;
}

// Frames of `method` over the targeted cross-date scenes: pooled within 5 m, the worst scene,
// fixes wrong by more than 10 m and the median time per frame.
std::vector<Target> CrossDateTargets(const std::vector<Scene>& scenes,
                                     const std::vector<RowResult>& rows,
                                     const std::string& method, const std::string& label) {
  int frames = 0, within = 0, wrong = 0;
  double worst = 101;
  std::string worst_scene;
  std::vector<double> times;
  std::vector<std::string> names;
  for (const Scene& scene : scenes) {
    if (!scene.cross_date || !scene.targeted) continue;
    const RowResult* row = FindRow(rows, scene.name, method);
    if (!row) continue;
    names.push_back(scene.name);
    for (const FrameRecord& r : row->records) {
      ++frames;
      within += r.success && r.error_m >= 0 && r.error_m <= 5;
      wrong += r.success && r.error_m > 10;
      times.push_back(r.time_s);
    }
    if (row->summary.within_5m_pct < worst) {
      worst = row->summary.within_5m_pct;
      worst_scene = scene.name;
    }
  }
  std::vector<Target> targets(3);
  targets[0].what = "cross-date (" + label + "): within 5 m >= 70% of all frames, >= 40% in each "
                    "scene";
  targets[1].what = "cross-date (" + label + "): no reported fix wrong by more than 10 m";
  targets[2].what = "cross-date (" + label + "): median time per frame <= 0.5 s";
  if (frames == 0) return targets;
  for (Target& t : targets) t.evaluated = true;
  std::sort(times.begin(), times.end());
  const double pct = 100.0 * within / frames;
  const double median = times[times.size() / 2];
  targets[0].measured = Pct(pct) + " of " + std::to_string(frames) + " frames (" + Join(names) +
                        "); worst scene " + worst_scene + " " + Pct(worst);
  targets[0].met = pct >= 70 && worst >= 40;
  if (pct < 70) targets[0].note = "missed by " + Fmt(70 - pct, 1) + " points";
  if (worst < 40) {
    targets[0].note += (targets[0].note.empty() ? "" : "; ") + worst_scene + " missed by " +
                       Fmt(40 - worst, 1) + " points";
  }
  targets[1].measured = std::to_string(wrong) + " fixes wrong by more than 10 m";
  targets[1].met = wrong == 0;
  if (wrong > 0) targets[1].note = std::to_string(wrong) + " such fixes";
  targets[2].measured = Seconds(median) + " s median over the frames";
  targets[2].met = median <= 0.5;
  if (!targets[2].met) targets[2].note = Missed(median, 0.5, "s", true);
  return targets;
}

std::vector<Target> Targets(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  std::vector<Target> targets;
  // Cross-date (issue 12), the default preset with the compass heading and without it; the
  // same-source scenes keep every frame within 5 m with it.
  for (const std::vector<Target>& group :
       {CrossDateTargets(scenes, rows, DefaultPreset(), DefaultPreset() + ", default"),
        CrossDateTargets(scenes, rows, NoHeadingMethod(DefaultPreset()),
                         NoHeadingMethod(DefaultPreset()) + ", no heading")}) {
    targets.insert(targets.end(), group.begin(), group.end());
  }
  for (const char* scene : {"turku-native", "turku-1m", "turku-hard"}) {
    Target t;
    t.what = std::string(scene) + " (" + DefaultPreset() + ", default): within 5 m 100%";
    if (const RowResult* row = FindRow(rows, scene, DefaultPreset())) {
      t.evaluated = true;
      t.measured = "within 5 m " + Pct(row->summary.within_5m_pct);
      t.met = row->summary.within_5m_pct >= 100;
      if (!t.met) t.note = "missed by " + Fmt(100 - row->summary.within_5m_pct, 1) + " points";
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = "turku-native (" + Label(preset, rows) + "): median error <= 0.5 m, within 5 m >= 99%";
    if (const RowResult* row = FindRow(rows, "turku-native", preset)) {
      t.evaluated = true;
      t.measured = "median " + Metres(row->summary.median_m) + " m, within 5 m " +
                   Pct(row->summary.within_5m_pct);
      t.met = row->summary.median_m <= 0.5 && row->summary.within_5m_pct >= 99;
      if (row->summary.median_m > 0.5) t.note += Missed(row->summary.median_m, 0.5, "m", true);
      if (row->summary.within_5m_pct < 99) {
        t.note += (t.note.empty() ? "" : "; ") + std::string("within 5 m missed by ") +
                  Fmt(99 - row->summary.within_5m_pct, 1) + " points";
      }
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = "turku-1m (" + Label(preset, rows) +
             "): within 5 m >= 90% and ALE <= 2.39 m (the paper's Village)";
    if (const RowResult* row = FindRow(rows, "turku-1m", preset)) {
      t.evaluated = true;
      t.measured = "within 5 m " + Pct(row->summary.within_5m_pct) + ", ALE " +
                   Metres(row->summary.ale_m) + " m";
      t.met = row->summary.within_5m_pct >= 90 && row->summary.ale_m <= 2.39;
      if (row->summary.within_5m_pct < 90) {
        t.note += "within 5 m missed by " + Fmt(90 - row->summary.within_5m_pct, 1) + " points";
      }
      if (row->summary.ale_m > 2.39) {
        t.note += (t.note.empty() ? "" : "; ") + Missed(row->summary.ale_m, 2.39, "m", true);
      }
    }
    targets.push_back(t);
  }
  for (const char* naive_method : {"naive-sift", "naive-sift-flann"}) {
    Target t;
    t.what = std::string("turku-1m: the naive baseline (") + naive_method +
             ") loses more than half the frames (within 5 m < 50%)";
    if (const RowResult* row = FindRow(rows, "turku-1m", naive_method)) {
      t.evaluated = true;
      t.measured = "naive within 5 m " + Pct(row->summary.within_5m_pct) + ", localized " +
                   Pct(LocalizedPct(*row));
      t.met = row->summary.within_5m_pct < 50;
      if (!t.met) {
        t.note = "it keeps " + Pct(row->summary.within_5m_pct) + " of the frames within 5 m";
      }
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = "turku-native (" + Label(preset, rows) +
             "): median time per frame <= 0.2 s, no position prior, paper-size map";
    if (const RowResult* row = FindRow(rows, "turku-native", preset)) {
      t.evaluated = true;
      t.measured = Seconds(row->summary.median_time_s) + " s median (" +
                   std::to_string(row->map_width) + " x " + std::to_string(row->map_height) +
                   " px map)";
      t.met = row->summary.median_time_s <= 0.2;
      if (!t.met) t.note = Missed(row->summary.median_time_s, 0.2, "s", true);
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    for (const char* naive_method : {"naive-sift", "naive-sift-flann"}) {
      Target t;
      t.what = "turku-native (" + Label(preset, rows) + "): >= 5x faster than " + naive_method +
               " at equal or better accuracy";
      const RowResult* row = FindRow(rows, "turku-native", preset);
      const RowResult* naive = FindRow(rows, "turku-native", naive_method);
      if (row && naive) {
        t.evaluated = true;
        const double ratio = naive->summary.median_time_s / row->summary.median_time_s;
        const bool accurate =
            row->summary.within_5m_pct >= naive->summary.within_5m_pct &&
            (naive->summary.localized == 0 || row->summary.median_m <= naive->summary.median_m);
        t.measured = Fmt(ratio, 1) + "x (" + Seconds(naive->summary.median_time_s) + " s vs " +
                     Seconds(row->summary.median_time_s) + " s); within 5 m " +
                     Pct(row->summary.within_5m_pct) + " vs " + Pct(naive->summary.within_5m_pct) +
                     ", median " + Metres(row->summary.median_m) + " m vs " +
                     Metres(naive->summary.median_m) + " m";
        t.met = ratio >= 5 && accurate;
        if (ratio < 5) t.note = "speed-up missed by " + Fmt(5 - ratio, 1) + "x";
        if (!accurate) t.note += (t.note.empty() ? "" : "; ") + std::string("less accurate");
      }
      targets.push_back(t);
    }
  }
  {
    Target t;
    t.what = "scaling (sift): time per frame grows < 2x when the map area grows 16x";
    const RowResult* one = FindRow(rows, "scale-1x", "sift");
    const RowResult* sixteen = FindRow(rows, "scale-16x", "sift");
    if (one && sixteen) {
      t.evaluated = true;
      const double growth = sixteen->summary.median_time_s / one->summary.median_time_s;
      t.measured = Fmt(growth, 2) + "x (" + Seconds(one->summary.median_time_s) + " s -> " +
                   Seconds(sixteen->summary.median_time_s) + " s)";
      const RowResult* e1 = FindRow(rows, "scale-1x", "sift-exhaustive");
      const RowResult* e16 = FindRow(rows, "scale-16x", "sift-exhaustive");
      if (e1 && e16) {
        t.measured +=
            "; exhaustive " + Fmt(e16->summary.median_time_s / e1->summary.median_time_s, 1) + "x";
      }
      t.met = growth < 2;
      if (!t.met) t.note = "missed by " + Fmt(growth - 2, 2) + "x";
    }
    targets.push_back(t);
  }
  // The learned plugins (issue 6), on the turku test region with the map at 1 m/px.
  {
    Target t;
    t.what = "turku-1m: GLVL retrieval (dnn-glvl) recall@1 above the classical retriever's (sift)";
    const RowResult* glvl = FindRow(rows, "turku-1m", "dnn-glvl");
    const RowResult* classical = FindRow(rows, "turku-1m", "sift");
    const RowResult* separate = FindRow(rows, "turku-1m", "dnn-glvl-separate");
    if (glvl && classical && !glvl->recall.empty() && !classical->recall.empty()) {
      t.evaluated = true;
      t.measured = "R@1 " + Pct(glvl->recall[0]) + " vs " + Pct(classical->recall[0]) +
                   " (dnn-glvl-separate " +
                   (separate && !separate->recall.empty() ? Pct(separate->recall[0]) : "-") + ")";
      t.met = glvl->recall[0] > classical->recall[0];
      if (!t.met)
        t.note = "missed by " + Fmt(classical->recall[0] - glvl->recall[0], 1) + " points";
    }
    targets.push_back(t);
  }
  {
    // The best learned method (Method::learned): the most frames within 5 m, then the lowest
    // median error.
    const RowResult* best = nullptr;
    for (const Method& method : Methods()) {
      if (!method.learned) continue;
      const RowResult* row = FindRow(rows, "turku-1m", method.name);
      if (!row) continue;
      if (!best || row->summary.within_5m_pct > best->summary.within_5m_pct ||
          (row->summary.within_5m_pct == best->summary.within_5m_pct &&
           row->summary.median_m < best->summary.median_m)) {
        best = row;
      }
    }
    const RowResult* sift = FindRow(rows, "turku-1m", "sift");
    Target t;
    t.what = "turku-1m: the best learned method (" + (best ? best->method : std::string("-")) +
             ") at least as accurate as sift and faster per frame";
    if (best && sift) {
      t.evaluated = true;
      t.measured = "within 5 m " + Pct(best->summary.within_5m_pct) + " vs " +
                   Pct(sift->summary.within_5m_pct) + ", median " + Metres(best->summary.median_m) +
                   " m vs " + Metres(sift->summary.median_m) + " m, " +
                   Seconds(best->summary.median_time_s) + " s vs " +
                   Seconds(sift->summary.median_time_s) + " s per frame (mean " +
                   Seconds(best->summary.mean_time_s) + " s vs " +
                   Seconds(sift->summary.mean_time_s) + " s)";
      // Equal at the table's precision (1 cm) counts as "as accurate".
      const bool accurate = best->summary.within_5m_pct >= sift->summary.within_5m_pct &&
                            best->summary.median_m <= sift->summary.median_m + 0.005;
      // Faster by the median and by the mean: a lower median alone was a 1% tie (2026-12-15).
      const bool faster = best->summary.median_time_s < sift->summary.median_time_s &&
                          best->summary.mean_time_s < sift->summary.mean_time_s;
      t.met = accurate && faster;
      if (!accurate) t.note = "less accurate";
      if (!faster) {
        t.note += (t.note.empty() ? "" : "; ") + std::string("time ") +
                  Fmt(best->summary.median_time_s / sift->summary.median_time_s, 2) +
                  "x sift's by the median, " +
                  Fmt(best->summary.mean_time_s / sift->summary.mean_time_s, 2) + "x by the mean";
      }
    }
    targets.push_back(t);
  }
  return targets;
}

// ---- plots --------------------------------------------------------------------------------------

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kDarkGrey(110, 110, 110);

cv::Scalar MethodColour(const std::string& method) {
  static const std::map<std::string, cv::Scalar> colours = {{"sift", {200, 90, 20}},
                                                            {"orb", {20, 140, 240}},
                                                            {"sift-exhaustive", {60, 160, 40}},
                                                            {"orb-exhaustive", {160, 60, 150}},
                                                            {"naive-sift", {40, 40, 220}},
                                                            {"naive-sift-flann", {130, 130, 250}},
                                                            {"sift-no-altitude", {90, 90, 90}},
                                                            {"dnn-glvl", {0, 150, 210}},
                                                            {"dnn-glvl-separate", {110, 200, 240}},
                                                            {"dnn-glvl-sift", {140, 40, 40}},
                                                            {"dnn-xfeat", {170, 170, 0}},
                                                            {"vlad-glvl", {0, 190, 110}},
                                                            {"glvl-xfeat", {200, 0, 200}},
                                                            {"xfeat-fine", {90, 50, 0}},
                                                            {"xfeat-lightglue", {0, 0, 160}},
                                                            {"xfeat-lightglue-no-heading",
                                                             {120, 120, 255}},
                                                            {"dnn-xfeat-no-heading",
                                                             {210, 210, 90}}};
  const auto it = colours.find(method);
  return it == colours.end() ? kBlack : it->second;
}

void Text(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.45,
          const cv::Scalar& colour = kBlack, int thickness = 1) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// A plot area with logarithmic y (and optionally x) axes.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;  // data range (log10 when the axis is logarithmic)
  bool log_x = false;
  cv::Point Map(double x, double y) const {
    const double lx = log_x ? std::log10(x) : x;
    const double ly = std::log10(std::max(y, std::pow(10.0, y0)));
    return {
        area.x + static_cast<int>(std::lround((lx - x0) / (x1 - x0) * area.width)),
        area.y + area.height - static_cast<int>(std::lround((ly - y0) / (y1 - y0) * area.height))};
  }
  void DrawYGrid(cv::Mat& image, const std::vector<double>& ticks, const std::string& unit) const {
    for (double tick : ticks) {
      const int y = Map(x0 == x1 ? 0 : (log_x ? std::pow(10.0, x0) : x0), tick).y;
      cv::line(image, {area.x, y}, {area.x + area.width, y}, kGrey, 1, cv::LINE_AA);
      std::ostringstream label;
      label << tick << unit;
      Text(image, label.str(), {area.x - 62, y + 5}, 0.4, kDarkGrey);
    }
    cv::rectangle(image, area, kDarkGrey, 1);
  }
};

void WriteErrorPlot(const std::string& path, const std::vector<Scene>& scenes,
                    const std::vector<RowResult>& rows) {
  std::vector<const Scene*> panels;
  for (const Scene& scene : scenes) {
    if (!IsScaling(scene) && FindRow(rows, scene.name, "sift")) panels.push_back(&scene);
  }
  if (panels.empty()) return;
  const int width = 1100, panel_height = 300, top = 44;
  cv::Mat image(top + panel_height * static_cast<int>(panels.size()) + 10, width, CV_8UC3,
                cv::Scalar::all(255));
  Text(image, "Localization error per frame against the frame-centre truth (log scale)", {70, 28},
       0.6);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Scene& scene = *panels[p];
    // Frame positions: the frame order of the row with the most frames.
    std::map<std::string, int> order;
    int total = 0;
    std::vector<const RowResult*> scene_rows;
    for (const RowResult& row : rows) {
      if (row.scene != scene.name) continue;
      scene_rows.push_back(&row);
      if (static_cast<int>(row.records.size()) > total) {
        total = static_cast<int>(row.records.size());
        order.clear();
        for (int i = 0; i < total; ++i) order[row.records[i].frame] = i;
      }
    }
    const int panel_top = top + static_cast<int>(p) * panel_height;
    Text(image, scene.name + " (" + std::to_string(total) + " frames, by frame index)",
         {70, panel_top + 20}, 0.5);
    // The band above the axes holds one row of "no fix" crosses per method.
    const int band = 12 * static_cast<int>(scene_rows.size()) + 6;
    Axes axes;
    axes.area = cv::Rect(70, panel_top + 30 + band, width - 300, panel_height - 70 - band);
    axes.x0 = -0.5;
    axes.x1 = std::max(1, total) - 0.5;
    axes.y0 = -2;  // 0.01 m
    axes.y1 = 3;   // 1000 m
    axes.DrawYGrid(image, {0.01, 0.1, 1, 10, 100, 1000}, " m");
    cv::rectangle(image, cv::Rect(axes.area.x, panel_top + 30, axes.area.width, band), kGrey, 1);
    Text(image, "no fix", {axes.area.x - 62, panel_top + 30 + band / 2 + 5}, 0.4, kDarkGrey);
    const int five = axes.Map(0, 5).y;
    const cv::Scalar pink(120, 120, 255);
    cv::line(image, {axes.area.x, five}, {axes.area.x + axes.area.width, five}, pink, 1,
             cv::LINE_AA);
    Text(image, "5 m", {axes.area.x + axes.area.width + 4, five + 4}, 0.4, pink);
    for (std::size_t m = 0; m < scene_rows.size(); ++m) {
      const RowResult& row = *scene_rows[m];
      const cv::Scalar colour = MethodColour(row.method);
      const bool full = row.records.size() == static_cast<std::size_t>(total);
      cv::Point previous(-1, -1);
      for (const FrameRecord& r : row.records) {
        const int index = order.count(r.frame) ? order[r.frame] : 0;
        const cv::Point at = axes.Map(index, std::min(std::max(r.error_m, 0.01), 999.0));
        if (!r.success) {
          cv::drawMarker(image, {at.x, panel_top + 30 + 9 + 12 * static_cast<int>(m)}, colour,
                         cv::MARKER_TILTED_CROSS, 8, 2, cv::LINE_AA);
          previous = {-1, -1};
          continue;
        }
        if (previous.x >= 0 && full) cv::line(image, previous, at, colour, 1, cv::LINE_AA);
        cv::circle(image, at, full ? 3 : 4, colour, full ? cv::FILLED : 2, cv::LINE_AA);
        previous = at;
      }
      // The key runs down the panel's right from the top of the "no fix" band, so that a dozen
      // methods fit.
      const int spacing = std::min(18, (panel_height - 50) / static_cast<int>(scene_rows.size()));
      const cv::Point key(width - 215, panel_top + 40 + spacing * static_cast<int>(m));
      cv::circle(image, key, 4, colour, full ? cv::FILLED : 2, cv::LINE_AA);
      Text(image, row.method + (full ? "" : " (" + std::to_string(row.frames) + " frames)"),
           {key.x + 10, key.y + 5}, 0.42);
    }
  }
  cv::imwrite(path, image);
}

void WriteScalingPlot(const std::string& path, const std::vector<RowResult>& rows) {
  std::vector<const RowResult*> series[2];
  const char* methods[2] = {"sift", "sift-exhaustive"};
  double max_time = 0.01, min_time = 10, max_area = 0, min_area = 1e9;
  for (int m = 0; m < 2; ++m) {
    for (int copies : {1, 4, 16, 64, kRegionCopies}) {
      const RowResult* row = FindRow(rows, "scale-" + std::to_string(copies) + "x", methods[m]);
      if (!row) continue;
      series[m].push_back(row);
      max_time = std::max(max_time, row->summary.median_time_s);
      min_time = std::min(min_time, row->summary.median_time_s);
      max_area = std::max(max_area, row->map_area_km2);
      min_area = std::min(min_area, row->map_area_km2);
    }
  }
  if (series[0].empty() && series[1].empty()) return;
  cv::Mat image(520, 820, CV_8UC3, cv::Scalar::all(255));
  Text(image, "Median time per frame vs map area (turku 1 m/px and its mosaics)", {70, 28}, 0.6);
  Axes axes;
  axes.area = cv::Rect(90, 60, 560, 390);
  axes.log_x = true;
  axes.x0 = std::floor(std::log10(min_area) * 2) / 2 - 0.15;
  axes.x1 = std::ceil(std::log10(max_area) * 2) / 2 + 0.15;
  axes.y0 = std::floor(std::log10(min_time));
  axes.y1 = std::ceil(std::log10(max_time));
  if (axes.y1 - axes.y0 < 2) axes.y1 = axes.y0 + 2;
  std::vector<double> ticks;
  for (int e = static_cast<int>(axes.y0); e <= static_cast<int>(axes.y1); ++e) {
    ticks.push_back(std::pow(10.0, e));
  }
  axes.DrawYGrid(image, ticks, " s");
  for (const RowResult* row : series[0].empty() ? series[1] : series[0]) {
    const int x = axes.Map(row->map_area_km2, ticks.front()).x;
    cv::line(image, {x, axes.area.y}, {x, axes.area.y + axes.area.height}, kGrey, 1);
    Text(image, Fmt(row->map_area_km2, row->map_area_km2 < 10 ? 2 : 1),
         {x - 16, axes.area.y + axes.area.height + 18}, 0.4, kDarkGrey);
  }
  Text(image, "map area, km^2 (log)", {axes.area.x + 200, axes.area.y + axes.area.height + 42},
       0.45, kDarkGrey);
  for (int m = 0; m < 2; ++m) {
    const cv::Scalar colour = MethodColour(methods[m]);
    cv::Point previous(-1, -1);
    for (const RowResult* row : series[m]) {
      const cv::Point at = axes.Map(row->map_area_km2, row->summary.median_time_s);
      if (previous.x >= 0) cv::line(image, previous, at, colour, 2, cv::LINE_AA);
      cv::circle(image, at, 4, colour, cv::FILLED, cv::LINE_AA);
      const std::string label = Seconds(row->summary.median_time_s) + " s";
      const cv::Point where(at.x + 8, at.y + (m == 0 ? 18 : -10));
      Text(image, label, where, 0.42, cv::Scalar::all(255), 4);  // a halo over the grid
      Text(image, label, where, 0.42, colour);
      previous = at;
    }
    const cv::Point key(axes.area.x + axes.area.width + 20, axes.area.y + 20 + 22 * m);
    cv::circle(image, key, 5, colour, cv::FILLED, cv::LINE_AA);
    Text(image, m == 0 ? "retrieval (sift)" : "exhaustive (sift)", {key.x + 10, key.y + 5}, 0.45);
  }
  cv::imwrite(path, image);
}

// The matcher table as curves: per pair set, the share of pairs whose corner error is at most x
// (log x from 1 to 100 px), one line per method.
void WriteMatcherPlot(const std::string& path, const std::vector<PairSet>& sets,
                      const std::vector<MatcherRow>& rows) {
  if (rows.empty() || sets.empty()) return;
  const int panel_width = 520, height = 420, left = 70;
  cv::Mat image(height, left + panel_width * static_cast<int>(sets.size()) + 200, CV_8UC3,
                cv::Scalar::all(255));
  Text(image, "Matcher level: share of pairs with corner error <= x (log x)", {left, 28}, 0.6);
  for (std::size_t p = 0; p < sets.size(); ++p) {
    const cv::Rect area(left + static_cast<int>(p) * panel_width, 60, panel_width - 60, 300);
    cv::rectangle(image, area, kDarkGrey, 1);
    Text(image, sets[p].name + " (" + std::to_string(sets[p].pairs.size()) + " pairs)",
         {area.x, area.y - 8}, 0.5);
    const auto x_of = [&](double px) {
      return area.x + static_cast<int>(std::lround(std::log10(px) / 2.0 * area.width));
    };
    const auto y_of = [&](double share) {
      return area.y + area.height - static_cast<int>(std::lround(share * area.height));
    };
    for (double tick : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0}) {
      const int x = x_of(tick);
      cv::line(image, {x, area.y}, {x, area.y + area.height}, kGrey, 1);
      Text(image, Fmt(tick, 0), {x - 8, area.y + area.height + 16}, 0.4, kDarkGrey);
    }
    for (int share = 0; share <= 100; share += 25) {
      const int y = y_of(share / 100.0);
      cv::line(image, {area.x, y}, {area.x + area.width, y}, kGrey, 1);
      if (p == 0) Text(image, std::to_string(share) + "%", {area.x - 45, y + 5}, 0.4, kDarkGrey);
    }
    Text(image, "corner error (px)", {area.x + area.width / 2 - 60, area.y + area.height + 36},
         0.45, kDarkGrey);
    int key = 0;
    for (const MatcherRow& row : rows) {
      if (row.set != sets[p].name || row.corner_errors_px.empty()) continue;
      std::vector<double> errors = row.corner_errors_px;
      std::sort(errors.begin(), errors.end());
      const cv::Scalar colour = MethodColour(row.method);
      cv::Point previous(-1, -1);
      for (int i = 0; i <= 200; ++i) {
        const double px = std::pow(10.0, i / 100.0);
        const double share =
            static_cast<double>(std::upper_bound(errors.begin(), errors.end(), px) -
                                errors.begin()) /
            errors.size();
        const cv::Point at(x_of(px), y_of(share));
        if (previous.x >= 0) cv::line(image, previous, at, colour, 2, cv::LINE_AA);
        previous = at;
      }
      if (p + 1 == sets.size()) {
        const cv::Point where(area.x + area.width + 20, area.y + 10 + 18 * key);
        cv::line(image, where, where + cv::Point(20, 0), colour, 2, cv::LINE_AA);
        Text(image, row.method, where + cv::Point(26, 5), 0.42);
      }
      ++key;
    }
  }
  cv::imwrite(path, image);
}

// ---- markdown -----------------------------------------------------------------------------------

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

// ---- uncertainty calibration --------------------------------------------------------------------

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

double WithinPct(const std::vector<CalibrationError>& errors, double scale, double floor_px) {
  if (errors.empty()) return 0;
  int within = 0;
  for (const CalibrationError& e : errors) {
    within += e.error_m <= std::hypot(scale * e.s_cov_m, floor_px * e.resolution_m);
  }
  return 100.0 * within / errors.size();
}

// The share of `row`'s fixes within sigma_m as the row ran, with its own model.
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
  double rows_wall_s = 0;
  std::string first_started = "?", last_started = "?";
  for (const RowResult& row : rows) {
    rows_wall_s += row.wall_s;
    if (row.started.empty()) continue;
    if (first_started == "?" || row.started < first_started) first_started = row.started;
    if (last_started == "?" || row.started > last_started) last_started = row.started;
  }

  // JSON: every number.
  {
    JsonObject root(0);
    root.Str("date", options.date)
        .Str("commit", info.commit)
        .Raw("machine", JsonObject(2)
                            .Str("cpu", info.cpu)
                            .Num("cores", info.cores)
                            .Str("opencv", info.opencv)
                            .Num("load_average_start", info.load_start)
                            .Num("load_average_end", info.load_end)
                            .ToString())
        .Raw("options", JsonObject(2)
                            .Bool("quick", options.quick)
                            .Num("frames_per_simulated_scene", options.frames)
                            .Num("exhaustive_frames", options.exhaustive_frames)
                            .Num("scaling_frames", options.scaling_frames)
                            .Num("scaling_exhaustive_frames", options.scaling_exhaustive_frames)
                            .ToString())
        .Num("suite_wall_s", info.wall_s)
        .Num("rows_wall_s", rows_wall_s)
        .Str("best_preset", BestPreset(rows));
    std::vector<std::string> scene_json;
    for (const Scene& scene : scenes) {
      scene_json.push_back(JsonObject(4)
                               .Str("name", scene.name)
                               .Str("description", scene.description)
                               .Str("map", scene.map_label)
                               .Num("copies", scene.copies)
                               .ToString());
    }
    root.Raw("scenes", JsonLines(scene_json, 2));
    std::vector<std::string> row_json;
    for (const RowResult& row : rows) row_json.push_back(RowJson(row));
    root.Raw("rows", JsonLines(row_json, 2));
    std::vector<std::string> target_json;
    for (const Target& t : targets) {
      target_json.push_back(JsonObject(4)
                                .Str("target", t.what)
                                .Str("measured", t.measured)
                                .Raw("met", t.evaluated ? (t.met ? "true" : "false") : "null")
                                .Str("note", t.note)
                                .ToString());
    }
    root.Raw("targets", JsonLines(target_json, 2));
    std::vector<std::string> matcher_json;
    for (const MatcherRow& row : matcher_rows) {
      matcher_json.push_back(JsonObject(4)
                                 .Str("set", row.set)
                                 .Str("method", row.method)
                                 .Num("pairs", row.pairs)
                                 .Num("matches_mean", row.matches_mean)
                                 .Num("correct_mean", row.correct_mean)
                                 .Num("precision_pct", row.precision_pct)
                                 .Num("solved_5px_pct", row.solved_5px_pct)
                                 .Num("solved_10px_pct", row.solved_10px_pct)
                                 .Num("corner_error_median_px", row.corner_error_median_px)
                                 .Num("time_median_s", row.time_median_s)
                                 .ToString());
    }
    root.Raw("matcher_table", JsonLines(matcher_json, 2));
    std::vector<std::string> calibration_rows;
    for (const CalibrationRow& row : calibration.rows) {
      calibration_rows.push_back(
          JsonObject(6)
              .Str("scene", row.scene)
              .Str("method", row.method)
              .Num("fixes", static_cast<double>(row.errors.size()))
              .Num("uncertainty_scale", row.scale)
              .Num("uncertainty_floor_px", row.floor)
              .Num("within_sigma_pct", AsRun(row))
              .Num("within_sigma_pct_fit",
                   row.own_model
                       ? std::numeric_limits<double>::quiet_NaN()
                       : WithinPct(row.errors, calibration.fit_scale, calibration.fit_floor))
              .ToString());
    }
    root.Raw("uncertainty_calibration", JsonObject(2)
                                            .Num("uncertainty_scale", calibration.scale)
                                            .Num("uncertainty_floor_px", calibration.floor)
                                            .Num("fit_uncertainty_scale", calibration.fit_scale)
                                            .Num("fit_uncertainty_floor_px", calibration.fit_floor)
                                            .Raw("rows", JsonLines(calibration_rows, 4))
                                            .ToString());
    std::ofstream(stem + ".json") << root.ToString() << "\n";
  }

  WriteErrorPlot(stem + "-errors.png", scenes, rows);
  WriteIntegrityPlot(stem + "-integrity.png", scenes, rows);
  WriteScalingPlot(stem + "-scaling.png", rows);
  WriteMatcherPlot(stem + "-matchers.png", pair_sets, matcher_rows);

  std::ostringstream md;
  md << "# glvl benchmark, " << options.date << (options.quick ? " (quick)" : "") << "\n\n"
     << "Code: commit " << info.commit << ". Machine: " << info.cpu << ", " << info.cores
     << " cores, OpenCV " << info.opencv << ". " << rows.size() << " rows, started between "
     << first_started << " and " << last_started << "; their wall times add up to "
     << Fmt(rows_wall_s / 60, 1)
     << " min (index builds included). Other work on the machine slows the timings: a time "
        "marked + was measured while the load average exceeded "
     << Fmt(kBusyLoad, 1)
     << " (each row's load average is in the JSON). Made by `make bench` (`glvl-bench`, see "
        "bench/README.md); all numbers in `"
     << stem_name << ".json`.\n\n";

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

  bool any_scaling = false;
  for (const RowResult& row : rows) any_scaling |= row.scene.rfind("scale-", 0) == 0;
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

  md << CalibrationSection(calibration);
  md << IntegritySection(scenes, rows);
  md << TrackingSection(scenes, rows);

  md << "\n## Targets\n\n| target | measured | status |\n|---|---|---|\n";
  for (const Target& t : targets) {
    md << "| " << t.what << " | " << (t.evaluated ? t.measured : "not measured") << " | "
       << (!t.evaluated ? "n/a"
           : t.met      ? "met"
                        : "**missed**: " + t.note)
       << " |\n";
  }
  md << "\nBest preset (highest within 5 m on turku-native, then the fastest): `"
     << BestPreset(rows) << "`; the default preset is `" << DefaultPreset()
     << "`. The naive baseline is run twice: with exact nearest neighbours (naive-sift, "
        "cv::BFMatcher) and with approximate ones (naive-sift-flann, as in OpenCV's "
        "feature-homography tutorial).\n";

  md << "\n## Plots\n\n![error per frame](" << stem_name << "-errors.png)\n\n![time per frame vs "
     << "map area](" << stem_name << "-scaling.png)\n";
  if (!matcher_rows.empty()) {
    md << "\n![matcher level: corner error](" << stem_name << "-matchers.png)\n";
  }
  if (fs::exists(stem + "-integrity.png")) {
    md << "\n![false fixes against availability](" << stem_name << "-integrity.png)\n";
  }

  if (!options.notes.empty() && fs::exists(options.notes)) {
    std::ifstream in(options.notes);
    std::stringstream notes;
    notes << in.rdbuf();
    md << "\n## Closing note\n\n" << notes.str();
  }
  const std::string path = stem + ".md";
  std::ofstream out(path);
  out << md.str();
  GLVL_CHECK_IO(out.good(), "cannot write '" << path << "'");
  return path;
}

}  // namespace glvl::bench
