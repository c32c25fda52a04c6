// One row of the benchmark, run in its own process: a method localizing a scene's frames.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <type_traits>
#include <opencv2/imgcodecs.hpp>

#include "bench/bench.h"
#include "bench/naive_baseline.h"
#include "bench/retrieval_dump.h"
#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/tracking/flight.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"
#include "libglvl/util/timer.h"
#include "plugins/builtin_plugins.h"

namespace glvl::bench {
namespace {

namespace fs = std::filesystem;

// The frame file names of `folder`, in the order LocalizeFlight takes them (ListFrames()).
std::vector<std::string> FrameNames(const std::string& folder) {
  std::vector<std::string> names;
  for (const std::string& path : ListFrames(folder)) {
    names.push_back(fs::path(path).filename().string());
  }
  return names;
}

// `count` frames spread evenly over `names` (all of them when count >= their number).
std::vector<std::string> EvenSubset(const std::vector<std::string>& names, int count) {
  const int n = static_cast<int>(names.size());
  if (count <= 0 || count >= n) return names;
  std::vector<std::string> subset;
  for (int i = 0; i < count; ++i) subset.push_back(names[(2 * i + 1) * n / (2 * count)]);
  return subset;
}

// The index resolution the sift preset uses on `map` (the naive baseline reads the map there).
double SiftIndexResolution(const GeoMap& map) {
  Config config = Preset("sift");
  return LocalizerOptions::FromConfig(config).index.Resolution(map);
}

std::vector<FrameResult> ToFrameResults(const std::vector<FrameRecord>& records,
                                        const std::vector<Fix>& fixes) {
  std::vector<FrameResult> results;
  for (std::size_t i = 0; i < records.size(); ++i) {
    FrameResult result;
    result.frame = records[i].frame;
    result.fix = fixes[i];
    results.push_back(result);
  }
  return results;
}

}  // namespace

double LoadAverage() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : 0;
}

namespace {

// A frame of a row: its scene part and name.
struct RowFrame {
  std::size_t part;
  std::string name;
};

// What localizes a part's frames: glvl's Localizer, or the naive baseline.
struct PartLocalizer {
  std::unique_ptr<Localizer> localizer;
  std::unique_ptr<NaiveSiftBaseline> naive;
};

// The part's localizer for `method`, its index built or loaded; the index's figures added to
// `row` (`first`: no part before this one).
PartLocalizer MakePartLocalizer(const SuiteOptions& options, const Scene& part,
                                const Method& method, const GeoMap& map, const std::string& label,
                                bool first, RowResult* row) {
  PartLocalizer made;
  const std::string index_path = options.work + "/index/" + part.index_key + "-" +
                                 (method.overrides.empty() ? method.preset : method.name) + ".idx";
  if (method.naive) {
    NaiveOptions naive_options;
    naive_options.resolution_m = SiftIndexResolution(map);
    naive_options.flann = method.flann;
    std::cerr << label << ": SIFT over the whole map at " << naive_options.resolution_m
              << " m/px\n";
    made.naive = std::make_unique<NaiveSiftBaseline>(map, naive_options);
    row->index_build_s += made.naive->build_seconds();
    row->map_features += made.naive->map_features();
    row->index_resolution_m = made.naive->resolution_m();
    row->patches += 1;
    return made;
  }
  ProgressBar bar(std::cerr, label + " index", ProgressBar::IsTerminal(2));
  Config config = MethodConfig(method);
  if (part.map_accuracy_m >= 0) config.Block("map").Set("accuracy_m", part.map_accuracy_m);
  made.localizer = std::make_unique<Localizer>(
      map, config, index_path,
      [&](std::size_t done, std::size_t total) { bar.Update(done, total); });
  bar.Finish();
  const Localizer& localizer = *made.localizer;
  const PatchIndex& index = localizer.index();
  row->index_build_s += index.build_seconds();
  row->index_loaded = localizer.index_loaded() && (row->index_loaded || first);
  row->index_file_mb += fs::file_size(index_path) / 1e6;
  row->index_resolution_m = index.resolution_m();
  row->uncertainty_scale = localizer.options().uncertainty_scale;
  row->uncertainty_floor_px = localizer.options().uncertainty_floor_px;
  for (const PatchIndex::Entry& entry : index.entries()) row->patches += entry.empty ? 0 : 1;
  return made;
}

// The part's frames as a flight, as glvl-localize and Python run it (LocalizeFlight), less what
// the method ignores.
Flight PartFlight(const Scene& part, const Method& method, const std::vector<std::string>& frames) {
  Flight flight;
  for (const std::string& name : frames) flight.frames.push_back(part.frames + "/" + name);
  flight.camera = Camera::Load(part.camera);
  if (!part.meta.empty()) flight.metas = ReadFrameMetaCsv(part.meta);
  flight.use_altitude = method.altitude;
  flight.use_heading = method.heading;
  if (method.tracking) {
    Config config = MethodConfig(method);
    flight.tracking = TrackingOptions::FromConfig(config);
  }
  flight.tracking.enabled = method.tracking;
  return flight;
}

// Every frame's fix; a Localizer's results (sources and map fixes) also in *tracked.
std::vector<Fix> LocalizeFrames(const PartLocalizer& with, const Flight& flight,
                                const std::vector<std::string>& frames, const std::string& label,
                                std::vector<FrameResult>* tracked) {
  std::vector<Fix> fixes;
  ProgressBar bar(std::cerr, label, ProgressBar::IsTerminal(2), "frames");
  const auto progress = [&](std::size_t done, std::size_t total) {
    bar.Update(done, total, done < total ? frames[done] : std::string());
  };
  if (with.naive) {  // not a Localizer: the same frames and inputs, its own Localize()
    for (std::size_t i = 0; i < frames.size(); ++i) {
      progress(i, frames.size());
      Fix fix;
      const cv::Mat image = ReadFrameImage(flight.frames[i], &fix.reason);
      if (!image.empty()) fix = with.naive->Localize(image, FlightFrame(flight, i));
      fixes.push_back(fix);
    }
    progress(frames.size(), frames.size());
  } else {
    *tracked = LocalizeFlight(*with.localizer, flight, progress);
    for (const FrameResult& result : *tracked) fixes.push_back(result.fix);
  }
  bar.Finish();
  return fixes;
}

// One record per frame from its fix (and, tracked, its source and map fix's error).
std::vector<FrameRecord> Records(const std::vector<std::string>& frames,
                                 const std::vector<Fix>& fixes,
                                 const std::vector<FrameResult>& tracked,
                                 const std::map<std::string, LatLon>& truth,
                                 const Method& method) {
  std::vector<FrameRecord> records;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameRecord record;
    const Fix& fix = fixes[i];
    record.frame = frames[i];
    record.success = fix.success;
    record.sigma_m = fix.sigma_m;
    record.time_s = fix.time_s;
    record.inliers = fix.inliers;
    record.candidates = fix.candidates_tried;
    record.reason = fix.reason;
    record.matches = fix.matches;
    record.evidence = fix.evidence;
    record.rejected = fix.rejected;
    record.confidence = !method.naive && (fix.success || fix.rejected) ? fix.confidence : -1;
    record.pl_m = fix.pl_m;
    if (!tracked.empty()) {
      const FrameResult& result = tracked[i];
      record.source = static_cast<int>(result.source);
      const auto t = truth.find(frames[i]);
      if (result.map_fix.success && t != truth.end()) {
        record.map_error_m = GeodesicDistance({result.map_fix.lat, result.map_fix.lon}, t->second);
      }
    }
    records.push_back(record);
  }
  return records;
}

// The records' errors against the part's truth (and second truth), every fit scored, the ones
// integrity rejected too (what the confidence threshold traded); the summary then counts the
// reported fixes only. Appends the scored results to *results and *alt.
void ScoreRecords(const std::vector<Fix>& fixes, const std::map<std::string, LatLon>& truth,
                  const std::map<std::string, LatLon>& truth_alt,
                  std::vector<FrameRecord>* records_out, RowResult* row,
                  std::vector<FrameResult>* results, std::vector<FrameResult>* alt) {
  std::vector<FrameRecord>& records = *records_out;
  std::vector<FrameResult> scored = ToFrameResults(records, fixes);
  for (FrameResult& result : scored) result.fix.success = result.fix.success || result.fix.rejected;
  ScoreResults(truth, &scored);
  for (std::size_t i = 0; i < scored.size(); ++i) {
    if (scored[i].fix.success) records[i].fit_error_m = scored[i].error_m;
    if (fixes[i].success) records[i].error_m = scored[i].error_m;
    scored[i].fix.success = fixes[i].success;
  }
  if (!truth_alt.empty()) {
    row->has_alt = true;
    std::vector<FrameResult> scored_alt = ToFrameResults(records, fixes);
    ScoreResults(truth_alt, &scored_alt);
    for (std::size_t i = 0; i < scored_alt.size(); ++i) {
      if (scored_alt[i].fix.success) records[i].error_alt_m = scored_alt[i].error_m;
    }
    alt->insert(alt->end(), scored_alt.begin(), scored_alt.end());
  }
  results->insert(results->end(), scored.begin(), scored.end());
}

// Retrieval alone: each record's rank of the first patch whose window holds the frame-centre
// truth, among the RecallK().back() best. With `dump_dir`, the queries, the patches holding each
// centre and the rankings are written there as well, into `dump_name` (retrieval_dump.h).
void MeasureRecall(const Localizer& localizer, const Flight& flight,
                   const std::vector<std::string>& frames, const GeoMap& map,
                   const std::map<std::string, LatLon>& truth, const std::string& label,
                   const std::string& dump_dir, const std::string& dump_name,
                   std::vector<FrameRecord>* records) {
  const int k = RecallK().back();
  const std::vector<PatchIndex::Entry>& entries = localizer.index().entries();
  const bool dump = !dump_dir.empty() && !localizer.index().descriptors().empty();
  std::vector<DumpedFrame> dumped;
  ProgressBar recall_bar(std::cerr, label + " recall", ProgressBar::IsTerminal(2));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    recall_bar.Update(i, frames.size());
    std::string reason;
    const cv::Mat image = ReadFrameImage(flight.frames[i], &reason);
    const std::vector<Candidate> candidates = localizer.Retrieve(image, FlightFrame(flight, i), k);
    const cv::Point2d truth_pixel = map.Wgs84ToPixel(truth.at(frames[i]));
    int rank = 0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (entries[candidates[c].patch].patch.Contains(truth_pixel)) {
        rank = static_cast<int>(c) + 1;
        break;
      }
    }
    (*records)[i].correct_rank = rank;
    if (dump) {
      DumpedFrame frame{frames[i], localizer.Describe(image, FlightFrame(flight, i)), {},
                        candidates};
      for (std::size_t p = 0; p < entries.size(); ++p) {
        if (entries[p].patch.Contains(truth_pixel)) {
          frame.truth_patches.push_back(static_cast<int>(p));
        }
      }
      dumped.push_back(std::move(frame));
    }
  }
  recall_bar.Update(frames.size(), frames.size());
  recall_bar.Finish();
  if (dump) {
    const std::string folder =
        DumpRetrieval(dump_dir, dump_name, label, localizer.index(), dumped);
    std::cerr << "glvl-bench: " << label << ": the retrieval of " << dumped.size()
              << " frames written to " << folder << "\n";
  }
}

// A dump folder's name for a row's label ("scale-1936x / sift") and part prefix ("tile/"):
// "scale-1936x-sift", "xbd-sift-tile"; a character other than [A-Za-z0-9._-] becomes '_'.
std::string DumpName(const std::string& label, const std::string& prefix) {
  std::string name;
  for (const char c : label + (prefix.empty() ? "" : "/" + prefix)) {
    if (c == ' ') continue;
    const bool plain = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-';
    name += c == '/' ? '-' : plain ? c : '_';
  }
  while (!name.empty() && name.back() == '-') name.pop_back();
  return name;
}

// Localizes `frames` (all of part `part`) with `method` and appends them to `row`, `results` and
// `alt` (scored against the part's truth and second truth), and the part's map and index figures
// to the row's. `prefix` goes before each frame's name in the records ("tile/").
void RunPart(const SuiteOptions& options, const Scene& part, const Method& method,
             const std::vector<std::string>& frames, const std::string& label,
             const std::string& prefix, RowResult* row, std::vector<FrameResult>* results,
             std::vector<FrameResult>* alt) {
  const GeoMap map = GeoMap::Open(part.map);
  if (row->map_width == 0) {
    row->map_width = map.width();
    row->map_height = map.height();
  }
  row->map_area_km2 += map.width() * map.height() * std::pow(map.meters_per_pixel(), 2) / 1e6;
  const std::map<std::string, LatLon> truth = ReadTruthCsv(part.truth);
  std::map<std::string, LatLon> truth_alt;
  if (!part.truth_alt.empty()) truth_alt = ReadTruthCsv(part.truth_alt);
  const PartLocalizer with =
      MakePartLocalizer(options, part, method, map, label, results->empty(), row);
  const Flight flight = PartFlight(part, method, frames);
  std::vector<FrameResult> tracked;  // LocalizeFlight's results (sources and map fixes)
  const std::vector<Fix> fixes = LocalizeFrames(with, flight, frames, label, &tracked);
  std::vector<FrameRecord> records = Records(frames, fixes, tracked, truth, method);
  ScoreRecords(fixes, truth, truth_alt, &records, row, results, alt);
  if (with.localizer && method.retrieval && method.altitude && !method.tracking) {
    MeasureRecall(*with.localizer, flight, frames, map, truth, label, options.dump_retrieval,
                  DumpName(label, prefix), &records);
  }
  for (FrameRecord& record : records) {
    record.frame = prefix + record.frame;
    row->records.push_back(record);
  }
}

}  // namespace

RowResult RunRow(const SuiteOptions& options, const Scene& scene, const Method& method) {
  RegisterBuiltinPlugins();
  Timer wall;
  RowResult row;
  row.scene = scene.name;
  row.method = method.name;
  row.preset = method.preset;
  row.load_before = LoadAverage();
  {
    const std::time_t now = std::time(nullptr);
    char buffer[32];
    std::strftime(buffer, sizeof(buffer), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    row.started = buffer;
  }
  // A composite scene's frames are chosen over all its parts, so that a subset (exhaustive rows)
  // spreads over the parts; a part without chosen frames is not run at all.
  const std::vector<Scene> parts = scene.parts.empty() ? std::vector<Scene>{scene} : scene.parts;
  std::vector<RowFrame> all;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (const std::string& name : FrameNames(parts[p].frames)) all.push_back({p, name});
  }
  row.scene_frames = static_cast<int>(all.size());
  int count = 0;
  if (scene.copies > 0) {
    count = method.exhaustive ? options.scaling_exhaustive_frames : options.scaling_frames;
  } else if (method.exhaustive && scene.simulated) {
    count = options.exhaustive_frames;
  }
  std::vector<std::string> ids;
  for (const RowFrame& frame : all) ids.push_back(std::to_string(frame.part) + "/" + frame.name);
  const std::vector<std::string> chosen = EvenSubset(ids, count);
  row.frames = static_cast<int>(chosen.size());
  row.map_parts = 0;
  std::vector<FrameResult> results, alt;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    std::vector<std::string> frames;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (all[i].part == p && std::find(chosen.begin(), chosen.end(), ids[i]) != chosen.end()) {
        frames.push_back(all[i].name);
      }
    }
    if (frames.empty()) continue;
    ++row.map_parts;
    const std::string label = scene.name + (scene.parts.empty() ? "" : " " + parts[p].name) +
                              " / " + method.name;
    RunPart(options, parts[p], method, frames, label,
            scene.parts.empty() ? "" : parts[p].name + "/", &row, &results, &alt);
  }
  row.summary = Summarize(results, row.index_build_s);
  if (row.has_alt) row.summary_alt = Summarize(alt, row.index_build_s);
  if (!method.naive && method.retrieval && method.altitude) {
    std::vector<int> hits(RecallK().size(), 0);
    for (const FrameRecord& record : row.records) {
      for (std::size_t j = 0; j < RecallK().size(); ++j) {
        if (record.correct_rank > 0 && record.correct_rank <= RecallK()[j]) ++hits[j];
      }
    }
    const double frames = std::max<double>(1, row.records.size());
    for (int hit : hits) row.recall.push_back(100.0 * hit / frames);
  }
  row.load_after = LoadAverage();
  row.wall_s = wall.Seconds();
  return row;
}

namespace {

// The per-frame fields as one list per field of the `records` block, but for `frame` (which makes
// the records) and `success` (a bool, kept as 0 and 1). Each field: its name, and a getter of a
// reference into the record (const for a const record).
template <typename Visit>
void ForEachRecordField(Visit&& visit) {
  visit("error_m", [](auto& r) -> auto& { return r.error_m; });
  visit("error_alt_m", [](auto& r) -> auto& { return r.error_alt_m; });
  visit("sigma_m", [](auto& r) -> auto& { return r.sigma_m; });
  visit("time_s", [](auto& r) -> auto& { return r.time_s; });
  visit("inliers", [](auto& r) -> auto& { return r.inliers; });
  visit("candidates", [](auto& r) -> auto& { return r.candidates; });
  visit("correct_rank", [](auto& r) -> auto& { return r.correct_rank; });
  visit("reason", [](auto& r) -> auto& { return r.reason; });
  // The FixEvidence, and the tentative matches.
  visit("matches", [](auto& r) -> auto& { return r.matches; });
  visit("log10_nfa", [](auto& r) -> auto& { return r.evidence.log10_nfa; });
  visit("inlier_ratio", [](auto& r) -> auto& { return r.evidence.inlier_ratio; });
  visit("inlier_spread", [](auto& r) -> auto& { return r.evidence.inlier_spread; });
  visit("anisotropy", [](auto& r) -> auto& { return r.evidence.anisotropy; });
  visit("scale_ratio", [](auto& r) -> auto& { return r.evidence.scale_ratio; });
  visit("runner_up_inliers", [](auto& r) -> auto& { return r.evidence.runner_up_inliers; });
  visit("screen_inliers", [](auto& r) -> auto& { return r.evidence.screen_inliers; });
  visit("screen_runner_up_inliers",
        [](auto& r) -> auto& { return r.evidence.screen_runner_up_inliers; });
  visit("confidence", [](auto& r) -> auto& { return r.confidence; });
  visit("pl_m", [](auto& r) -> auto& { return r.pl_m; });
  visit("fit_error_m", [](auto& r) -> auto& { return r.fit_error_m; });
  visit("source", [](auto& r) -> auto& { return r.source; });
  visit("map_error_m", [](auto& r) -> auto& { return r.map_error_m; });
}

void SaveRecords(const std::vector<FrameRecord>& records, Config& block) {
  std::vector<std::string> names;
  std::vector<int> success;
  for (const FrameRecord& r : records) {
    names.push_back(r.frame);
    success.push_back(r.success ? 1 : 0);
  }
  block.Set("frame", names);
  block.Set("success", success);
  ForEachRecordField([&](const char* name, auto field) {
    using T = std::decay_t<std::invoke_result_t<decltype(field), FrameRecord&>>;
    std::vector<T> values;
    for (const FrameRecord& r : records) {
      if constexpr (std::is_arithmetic_v<T>) {
        // YAML has no infinity that yaml-cpp reads back: a log NFA past every bound is 1e9.
        values.push_back(std::isfinite(static_cast<double>(field(r))) ? field(r) : T(1e9));
      } else {
        values.push_back(field(r));
      }
    }
    block.Set(name, values);
  });
}

void LoadRecords(Config& block, std::vector<FrameRecord>* records) {
  std::vector<std::string> names;
  std::vector<int> success;
  block.Read("frame", &names);
  block.Read("success", &success);
  GLVL_CHECK_ARG(success.size() == names.size(),
                 block.Where("success") << ": " << success.size() << " values for "
                                        << names.size() << " frames");
  for (std::size_t i = 0; i < names.size(); ++i) {
    FrameRecord r;
    r.frame = names[i];
    r.success = success[i] != 0;
    records->push_back(r);
  }
  ForEachRecordField([&](const char* name, auto field) {
    using T = std::decay_t<std::invoke_result_t<decltype(field), FrameRecord&>>;
    std::vector<T> values;
    block.Read(name, &values);
    if (values.size() != records->size()) return;  // a row cached before the field was recorded
    for (std::size_t i = 0; i < values.size(); ++i) field((*records)[i]) = values[i];
  });
  for (FrameRecord& r : *records) r.rejected = !r.success && r.confidence >= 0;
}

void Bind(Config& block, Summary* s) {
  block.Read("frames", &s->frames);
  block.Read("localized", &s->localized);
  block.Read("ale_m", &s->ale_m);
  block.Read("median_m", &s->median_m);
  block.Read("p90_m", &s->p90_m);
  block.Read("within_5m_pct", &s->within_5m_pct);
  block.Read("within_10m_pct", &s->within_10m_pct);
  block.Read("within_sigma_pct", &s->within_sigma_pct);
  block.Read("median_time_s", &s->median_time_s);
  block.Read("mean_time_s", &s->mean_time_s);
  block.Read("index_time_s", &s->index_time_s);
}

// A row's fields but its records; absent keys (a row cached before they were recorded) keep
// their defaults.
void BindRow(Config& config, RowResult* row) {
  config.Read("scene", &row->scene);
  config.Read("method", &row->method);
  config.Read("preset", &row->preset);
  config.Read("frames", &row->frames);
  config.Read("scene_frames", &row->scene_frames);
  Config summary = config.Block("summary");
  Bind(summary, &row->summary);
  config.Read("has_alt", &row->has_alt);
  if (row->has_alt) {
    Config summary_alt = config.Block("summary_alt");
    Bind(summary_alt, &row->summary_alt);
  }
  config.Read("index_build_s", &row->index_build_s);
  config.Read("index_loaded", &row->index_loaded);
  config.Read("index_file_mb", &row->index_file_mb);
  config.Read("patches", &row->patches);
  config.Read("index_resolution_m", &row->index_resolution_m);
  config.Read("map_width", &row->map_width);
  config.Read("map_height", &row->map_height);
  config.Read("map_parts", &row->map_parts);
  config.Read("map_area_km2", &row->map_area_km2);
  double map_features = static_cast<double>(row->map_features);  // a count past int's range
  config.Read("map_features", &map_features);
  row->map_features = static_cast<long>(map_features);
  config.Read("recall", &row->recall);
  config.Read("uncertainty_scale", &row->uncertainty_scale);
  config.Read("uncertainty_floor_px", &row->uncertainty_floor_px);
  config.Read("wall_s", &row->wall_s);
  config.Read("started", &row->started);
  config.Read("load_before", &row->load_before);
  config.Read("load_after", &row->load_after);
  config.Read("peak_rss_mb", &row->peak_rss_mb);
}

}  // namespace

// Rows travel from the child to the driver as a config file (YAML), read back with Config.
void RowResult::Save(const std::string& path) const {
  RowResult row = *this;
  Config config;
  BindRow(config, &row);  // an empty config: every Read() writes the value it holds
  Config records_block = config.Block("records");
  SaveRecords(records, records_block);
  config.Save(path);
}

RowResult RowResult::Load(const std::string& path) {
  Config config = Config::Load(path);
  RowResult row;
  BindRow(config, &row);
  Config records_block = config.Block("records");
  LoadRecords(records_block, &row.records);
  return row;
}

}  // namespace glvl::bench
