#include "bench/targets.h"

#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "bench/report_util.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/strings.h"

namespace glvl::bench {
namespace {

// bench/targets.yaml: the thresholds, and the scenes and methods each group is measured on.
struct Thresholds {
  double cross_within_pct, cross_worst_pct, cross_wrong_m, cross_time_s;
  std::vector<std::string> default_scenes;
  std::string native_scene, village_scene;
  double default_within_pct, native_median_m, native_within_pct, village_within_pct, village_ale_m;
  std::vector<std::string> naive_methods;
  double naive_within_pct, native_time_s, speedup;
  std::string best_scene;
  std::vector<std::string> best_candidates;
  std::string scaling_method, scaling_exhaustive, scaling_from, scaling_to;
  double time_growth;
  std::string learned_scene, glvl_retrieval, glvl_separate, classical;
};

// A key of the file and where its value goes.
using Value = std::variant<double*, std::string*, std::vector<std::string>*>;
using Keys = std::vector<std::pair<const char*, Value>>;

// Each block of the file and its keys, in the file's order.
std::vector<std::pair<const char*, Keys>> FileKeys(Thresholds& t) {
  return {{"cross_date",
           {{"within_5m_pct", &t.cross_within_pct},
            {"worst_scene_within_5m_pct", &t.cross_worst_pct},
            {"wrong_m", &t.cross_wrong_m},
            {"median_time_s", &t.cross_time_s}}},
          {"same_source",
           {{"default_scenes", &t.default_scenes},
            {"default_within_5m_pct", &t.default_within_pct},
            {"native_scene", &t.native_scene},
            {"native_median_m", &t.native_median_m},
            {"native_within_5m_pct", &t.native_within_pct},
            {"village_scene", &t.village_scene},
            {"village_within_5m_pct", &t.village_within_pct},
            {"village_ale_m", &t.village_ale_m}}},
          {"baseline",
           {{"naive_methods", &t.naive_methods},
            {"naive_within_5m_pct", &t.naive_within_pct},
            {"native_median_time_s", &t.native_time_s},
            {"speedup", &t.speedup}}},
          {"best_preset", {{"scene", &t.best_scene}, {"candidates", &t.best_candidates}}},
          {"scaling",
           {{"method", &t.scaling_method},
            {"time_growth", &t.time_growth},
            {"exhaustive_method", &t.scaling_exhaustive},
            {"from_scene", &t.scaling_from},
            {"to_scene", &t.scaling_to}}},
          {"learned",
           {{"scene", &t.learned_scene},
            {"retrieval_method", &t.glvl_retrieval},
            {"separate_method", &t.glvl_separate},
            {"classical_method", &t.classical}}}};
}

// Every method the file names is one of bench/methods.yaml.
void CheckMethods(const Thresholds& t, const std::string& path) {
  std::vector<std::string> methods = t.naive_methods;
  methods.insert(methods.end(), t.best_candidates.begin(), t.best_candidates.end());
  for (const std::string* m : {&t.scaling_method, &t.scaling_exhaustive, &t.glvl_retrieval,
                               &t.glvl_separate, &t.classical}) {
    methods.push_back(*m);
  }
  GLVL_CHECK_ARG(!t.best_candidates.empty(), path << ": best_preset.candidates is empty");
  for (const std::string& method : methods) RequireMethod(method, path);
}

// Every scene the file names is one of the suite's scene file (bench/scenes.yaml, which the
// targets are written for; a scene it leaves out, for want of data, is "not measured").
void CheckScenes(const Thresholds& t, const std::string& path) {
  const std::string scene_file = GLVL_BENCH_SOURCE_DIR "/bench/scenes.yaml";
  const Config scenes = Config::Load(scene_file).Block("scenes");
  std::vector<std::pair<std::string, std::string>> named = {
      {"same_source.native_scene", t.native_scene}, {"same_source.village_scene", t.village_scene},
      {"best_preset.scene", t.best_scene},          {"scaling.from_scene", t.scaling_from},
      {"scaling.to_scene", t.scaling_to},           {"learned.scene", t.learned_scene}};
  for (const std::string& scene : t.default_scenes) {
    named.push_back({"same_source.default_scenes", scene});
  }
  for (const auto& [key, scene] : named) {
    GLVL_CHECK_ARG(scenes.Has(scene), path << ": " << key << " names '" << scene
                                           << "', not a scene of " << scene_file);
  }
}

const Thresholds& Limits() {
  static const Thresholds limits = [] {
    const std::string path = GLVL_BENCH_SOURCE_DIR "/bench/targets.yaml";
    Thresholds t;
    Config file = Config::Load(path);
    for (const auto& [name, keys] : FileKeys(t)) {
      Config block = file.Block(name);
      for (const auto& [key, value] : keys) {
        std::visit(
            [&](auto* target) { *target = block.Require<std::decay_t<decltype(*target)>>(key); },
            value);
      }
      block.CheckNoUnknownKeys();
    }
    file.CheckNoUnknownKeys();
    CheckMethods(t, path);
    CheckScenes(t, path);
    return t;
  }();
  return limits;
}

// A threshold as the targets' text writes it: 70, 0.5, 2.39.
std::string Num(double value) { return GLVL_MESSAGE(value); }

std::string Missed(double measured, double target, const std::string& unit, bool upper) {
  const double by = upper ? measured - target : target - measured;
  return "missed by " + Fmt(by, unit == "s" ? 3 : 2) + " " + unit + " (" +
         Fmt(100.0 * by / target, 0) + "% of the target)";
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
// fixes wrong by more than cross_date.wrong_m and the median time per frame.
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
      wrong += r.success && r.error_m > Limits().cross_wrong_m;
      times.push_back(r.time_s);
    }
    if (row->summary.within_5m_pct < worst) {
      worst = row->summary.within_5m_pct;
      worst_scene = scene.name;
    }
  }
  std::vector<Target> targets(3);
  const Thresholds& limit = Limits();
  targets[0].what = "cross-date (" + label + "): within 5 m >= " + Num(limit.cross_within_pct) +
                    "% of all frames, >= " + Num(limit.cross_worst_pct) + "% in each scene";
  targets[1].what = "cross-date (" + label + "): no reported fix wrong by more than " +
                    Num(limit.cross_wrong_m) + " m";
  targets[2].what =
      "cross-date (" + label + "): median time per frame <= " + Num(limit.cross_time_s) + " s";
  if (frames == 0) return targets;
  for (Target& t : targets) t.evaluated = true;
  std::sort(times.begin(), times.end());
  const double pct = 100.0 * within / frames;
  const double median = times[times.size() / 2];
  targets[0].measured = Pct(pct) + " of " + std::to_string(frames) + " frames (" + Join(names) +
                        "); worst scene " + worst_scene + " " + Pct(worst);
  targets[0].met = pct >= limit.cross_within_pct && worst >= limit.cross_worst_pct;
  if (pct < limit.cross_within_pct) {
    targets[0].note = "missed by " + Fmt(limit.cross_within_pct - pct, 1) + " points";
  }
  if (worst < limit.cross_worst_pct) {
    targets[0].note += (targets[0].note.empty() ? "" : "; ") + worst_scene + " missed by " +
                       Fmt(limit.cross_worst_pct - worst, 1) + " points";
  }
  targets[1].measured =
      std::to_string(wrong) + " fixes wrong by more than " + Num(limit.cross_wrong_m) + " m";
  targets[1].met = wrong == 0;
  if (wrong > 0) targets[1].note = std::to_string(wrong) + " such fixes";
  targets[2].measured = Seconds(median) + " s median over the frames";
  targets[2].met = median <= limit.cross_time_s;
  if (!targets[2].met) targets[2].note = Missed(median, limit.cross_time_s, "s", true);
  return targets;
}

// The same-source scenes: every frame within 5 m with the default preset; the native and village
// scenes (targets.yaml) against the paper with each target preset.
std::vector<Target> SameSourceTargets(const std::vector<RowResult>& rows) {
  const Thresholds& limit = Limits();
  std::vector<Target> targets;
  for (const std::string& scene : limit.default_scenes) {
    Target t;
    t.what = scene + " (" + DefaultPreset() + ", default): within 5 m " +
             Num(limit.default_within_pct) + "%";
    if (const RowResult* row = FindRow(rows, scene, DefaultPreset())) {
      t.evaluated = true;
      t.measured = "within 5 m " + Pct(row->summary.within_5m_pct);
      t.met = row->summary.within_5m_pct >= limit.default_within_pct;
      if (!t.met) {
        t.note = "missed by " + Fmt(limit.default_within_pct - row->summary.within_5m_pct, 1) +
                 " points";
      }
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = limit.native_scene + " (" + Label(preset, rows) + "): median error <= " +
             Num(limit.native_median_m) + " m, within 5 m >= " + Num(limit.native_within_pct) + "%";
    if (const RowResult* row = FindRow(rows, limit.native_scene, preset)) {
      t.evaluated = true;
      t.measured = "median " + Metres(row->summary.median_m) + " m, within 5 m " +
                   Pct(row->summary.within_5m_pct);
      t.met = row->summary.median_m <= limit.native_median_m &&
              row->summary.within_5m_pct >= limit.native_within_pct;
      if (row->summary.median_m > limit.native_median_m) {
        t.note += Missed(row->summary.median_m, limit.native_median_m, "m", true);
      }
      if (row->summary.within_5m_pct < limit.native_within_pct) {
        t.note += (t.note.empty() ? "" : "; ") + std::string("within 5 m missed by ") +
                  Fmt(limit.native_within_pct - row->summary.within_5m_pct, 1) + " points";
      }
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = limit.village_scene + " (" + Label(preset, rows) + "): within 5 m >= " +
             Num(limit.village_within_pct) + "% and ALE <= " + Num(limit.village_ale_m) +
             " m (the paper's Village)";
    if (const RowResult* row = FindRow(rows, limit.village_scene, preset)) {
      t.evaluated = true;
      t.measured = "within 5 m " + Pct(row->summary.within_5m_pct) + ", ALE " +
                   Metres(row->summary.ale_m) + " m";
      t.met = row->summary.within_5m_pct >= limit.village_within_pct &&
              row->summary.ale_m <= limit.village_ale_m;
      if (row->summary.within_5m_pct < limit.village_within_pct) {
        t.note += "within 5 m missed by " +
                  Fmt(limit.village_within_pct - row->summary.within_5m_pct, 1) + " points";
      }
      if (row->summary.ale_m > limit.village_ale_m) {
        t.note += (t.note.empty() ? "" : "; ") +
                  Missed(row->summary.ale_m, limit.village_ale_m, "m", true);
      }
    }
    targets.push_back(t);
  }
  return targets;
}

// Against the naive OpenCV baseline, and the time per frame on the paper-size map.
std::vector<Target> BaselineTargets(const std::vector<RowResult>& rows) {
  const Thresholds& limit = Limits();
  std::vector<Target> targets;
  for (const std::string& naive_method : limit.naive_methods) {
    Target t;
    t.what = limit.village_scene + ": the naive baseline (" + naive_method +
             ") loses more than half the frames (within 5 m < " + Num(limit.naive_within_pct) +
             "%)";
    if (const RowResult* row = FindRow(rows, limit.village_scene, naive_method)) {
      t.evaluated = true;
      t.measured = "naive within 5 m " + Pct(row->summary.within_5m_pct) + ", localized " +
                   Pct(LocalizedPct(*row));
      t.met = row->summary.within_5m_pct < limit.naive_within_pct;
      if (!t.met) {
        t.note = "it keeps " + Pct(row->summary.within_5m_pct) + " of the frames within 5 m";
      }
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    Target t;
    t.what = limit.native_scene + " (" + Label(preset, rows) +
             "): median time per frame <= " + Num(limit.native_time_s) +
             " s, no position prior, paper-size map";
    if (const RowResult* row = FindRow(rows, limit.native_scene, preset)) {
      t.evaluated = true;
      t.measured = Seconds(row->summary.median_time_s) + " s median (" +
                   std::to_string(row->map_width) + " x " + std::to_string(row->map_height) +
                   " px map)";
      t.met = row->summary.median_time_s <= limit.native_time_s;
      if (!t.met) t.note = Missed(row->summary.median_time_s, limit.native_time_s, "s", true);
    }
    targets.push_back(t);
  }
  for (const std::string& preset : TargetPresets(rows)) {
    for (const std::string& naive_method : limit.naive_methods) {
      Target t;
      t.what = limit.native_scene + " (" + Label(preset, rows) + "): >= " + Num(limit.speedup) +
               "x faster than " + naive_method + " at equal or better accuracy";
      const RowResult* row = FindRow(rows, limit.native_scene, preset);
      const RowResult* naive = FindRow(rows, limit.native_scene, naive_method);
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
        t.met = ratio >= limit.speedup && accurate;
        if (ratio < limit.speedup) {
          t.note = "speed-up missed by " + Fmt(limit.speedup - ratio, 1) + "x";
        }
        if (!accurate) t.note += (t.note.empty() ? "" : "; ") + std::string("less accurate");
      }
      targets.push_back(t);
    }
  }
  return targets;
}

// How the time per frame grows with the map: from one scaling scene to a larger one.
std::vector<Target> ScalingTargets(const std::vector<Scene>& scenes,
                                   const std::vector<RowResult>& rows) {
  std::vector<Target> targets;
  {
    Target t;
    const Thresholds& limits = Limits();
    const double limit = limits.time_growth;
    const auto copies = [&](const std::string& name) {
      for (const Scene& scene : scenes) {
        if (scene.name == name) return scene.copies;
      }
      return 0;
    };
    const int from = copies(limits.scaling_from), to = copies(limits.scaling_to);
    t.what = "scaling (" + limits.scaling_method + "): time per frame grows < " + Num(limit) +
             "x when the map area grows " + (from > 0 ? std::to_string(to / from) : "?") + "x (" +
             limits.scaling_from + " to " + limits.scaling_to + ")";
    const RowResult* one = FindRow(rows, limits.scaling_from, limits.scaling_method);
    const RowResult* sixteen = FindRow(rows, limits.scaling_to, limits.scaling_method);
    if (one && sixteen) {
      t.evaluated = true;
      const double growth = sixteen->summary.median_time_s / one->summary.median_time_s;
      t.measured = Fmt(growth, 2) + "x (" + Seconds(one->summary.median_time_s) + " s -> " +
                   Seconds(sixteen->summary.median_time_s) + " s)";
      const RowResult* e1 = FindRow(rows, limits.scaling_from, limits.scaling_exhaustive);
      const RowResult* e16 = FindRow(rows, limits.scaling_to, limits.scaling_exhaustive);
      if (e1 && e16) {
        t.measured +=
            "; exhaustive " + Fmt(e16->summary.median_time_s / e1->summary.median_time_s, 1) + "x";
      }
      t.met = growth < limit;
      if (!t.met) t.note = "missed by " + Fmt(growth - limit, 2) + "x";
    }
    targets.push_back(t);
  }
  return targets;
}

// The learned plugins (issue 6), on the turku test region with the map at 1 m/px.
std::vector<Target> LearnedTargets(const std::vector<RowResult>& rows) {
  const Thresholds& limit = Limits();
  const std::string& scene = limit.learned_scene;
  std::vector<Target> targets;
  {
    Target t;
    t.what = scene + ": GLVL retrieval (" + limit.glvl_retrieval +
             ") recall@1 above the classical retriever's (" + limit.classical + ")";
    const RowResult* glvl = FindRow(rows, scene, limit.glvl_retrieval);
    const RowResult* classical = FindRow(rows, scene, limit.classical);
    const RowResult* separate = FindRow(rows, scene, limit.glvl_separate);
    if (glvl && classical && !glvl->recall.empty() && !classical->recall.empty()) {
      t.evaluated = true;
      t.measured = "R@1 " + Pct(glvl->recall[0]) + " vs " + Pct(classical->recall[0]) + " (" +
                   limit.glvl_separate + " " +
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
      const RowResult* row = FindRow(rows, scene, method.name);
      if (!row) continue;
      if (!best || row->summary.within_5m_pct > best->summary.within_5m_pct ||
          (row->summary.within_5m_pct == best->summary.within_5m_pct &&
           row->summary.median_m < best->summary.median_m)) {
        best = row;
      }
    }
    const RowResult* sift = FindRow(rows, scene, limit.classical);
    Target t;
    t.what = scene + ": the best learned method (" + (best ? best->method : std::string("-")) +
             ") at least as accurate as " + limit.classical + " and faster per frame";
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
                  "x " + limit.classical + "'s by the median, " +
                  Fmt(best->summary.mean_time_s / sift->summary.mean_time_s, 2) + "x by the mean";
      }
    }
    targets.push_back(t);
  }
  return targets;
}

}  // namespace

std::vector<std::string> TargetPresets(const std::vector<RowResult>& rows) {
  const std::string best = BestPreset(rows);
  if (best == DefaultPreset()) return {best};
  return {best, DefaultPreset()};
}

const std::string& BestPresetScene() { return Limits().best_scene; }

std::string BestPreset(const std::vector<RowResult>& rows) {
  const RowResult* best = nullptr;
  for (const std::string& preset : Limits().best_candidates) {
    const RowResult* row = FindRow(rows, Limits().best_scene, preset);
    if (!row) continue;
    if (!best || row->summary.within_5m_pct > best->summary.within_5m_pct ||
        (row->summary.within_5m_pct == best->summary.within_5m_pct &&
         row->summary.median_time_s < best->summary.median_time_s)) {
      best = row;
    }
  }
  return best ? best->method : Limits().best_candidates.front();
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
  for (const auto& group : {SameSourceTargets(rows), BaselineTargets(rows),
                            ScalingTargets(scenes, rows), LearnedTargets(rows)}) {
    targets.insert(targets.end(), group.begin(), group.end());
  }
  return targets;
}

}  // namespace glvl::bench
