// The benchmark suite's shared types: the suite options, the scenes and methods it runs, and the
// result of one row (one method on one scene), which a child process writes and the driver reads.
//
// Layout of a run (see bench/README.md):
//   glvl-bench                      the driver: prepares the scenes, runs every row in its own
//                                   child process (fork + exec of itself, peak RSS from wait4),
//                                   then writes bench/results/<date>.{md,json} and the plots;
//   glvl-bench --child-row S:M ...  one row, scene S and method M, its result to --child-out.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "libglvl/localization/evaluation.h"
#include "libglvl/util/config.h"

namespace glvl::bench {

struct SuiteOptions {
  std::string root;            // repository root
  std::string data;            // shared real data (turku tiles)
  std::string work;            // caches: simulated scenes, maps, indexes, row results
  std::string results;         // where <date>.md, <date>.json and the plots go
  std::string date;            // YYYY-MM-DD of the results files
  bool quick = false;          // fewer frames, for development
  int frames = 50;             // frames per simulated scene
  int crossdate_tile_frames = 3;  // frames per xBD tile (cross-date scene of 36 small maps)
  int crossdate_frames = 40;      // frames of the Joplin cross-date flight
  int sequential_frames = 50;     // frames per xBD tile of the sequential (tracking) flights
  int exhaustive_frames = 16;  // evenly spaced subset for the exhaustive rows
  int scaling_frames = 20;     // frames of the retrieval rows of the scaling study
  int scaling_exhaustive_frames = 6;
  bool scaling = true;            // run the scaling study
  // --region: also the region-scale row, 44 x 44 copies (about 1,000 km2), sift only
  bool region = false;
  bool crossdate = true;          // run the cross-date scenes and the matcher table
  bool reuse = false;             // keep row results of an earlier identical run (same signature)
  std::vector<std::string> only;  // run only rows whose "scene:method" contains one of these
  std::string notes;  // hand-written closing note appended to the results (may be empty)
  std::string scenes;  // the scene file (default ROOT/bench/scenes.yaml)
  // --dump-retrieval: where the rows run write their retrieval stage (retrieval_dump.h); not
  // part of Signature(): it changes no figure
  std::string dump_retrieval;

  // Folder of the simulated scenes (separate for --quick, which has fewer frames).
  std::string SimDir() const;
  // Text that a cached row result must match to be reused.
  std::string Signature() const;
};

// A map and a set of frames with ground truth, or (parts non-empty) several such pairs whose
// frames are scored together: the xBD tiles, each a small map of its own with the frames
// rendered from the same ground on another date.
struct Scene {
  std::string name;         // "turku-native"
  std::string description;  // one line, for the results
  std::string map;          // GeoMap::Open() path
  std::string map_label;    // how the results name the map ("turku tiles, 0.134 m/px")
  std::string index_key;    // index cache files are <work>/index/<index_key>-<preset>.idx
  std::string frames;       // folder of frames
  std::string truth;        // CSV frame,lat,lon: the frame-centre ground point
  std::string truth_alt;    // a second truth to score against (brighton: truth_centre.csv)
  std::string meta;         // meta CSV (simulated scenes); empty: EXIF/XMP of each frame
  std::string camera;       // camera YAML
  bool simulated = false;
  int copies = 0;  // scaling maps: copies of the 1 m/px map (1, 4, 16, 64; 1936 with --region)
  // Frames rendered from a map of another date than the one searched (the issue-12 scenes).
  bool cross_date = false;
  // The map's accuracy against the frames (map.accuracy_m; -1: the library's default, 4 map
  // pixels, as for a user's older map from another sensor): 0 for frames rendered from the very
  // map searched, brighton's orthophoto of the same flight its own.
  double map_accuracy_m = -1;
  // Targets hold for the scene (the Joplin tornado pair is reported, not targeted).
  bool targeted = true;
  // A dense flight (frames 6 m apart) for the tracking rows (issue 14), and the frames blacked
  // out in it: [blackout_start, blackout_end) of each part, none when blackout_end is 0.
  bool sequential = false;
  int blackout_start = 0, blackout_end = 0;
  std::vector<Scene> parts;  // a composite scene: its parts, each with its own map and frames
  std::vector<std::string> methods;  // the methods it runs (bench/methods.yaml), in order
};
// A scene's fields as one block (libglvl/util/options.h), its parts as nested blocks by name;
// `name` is its key. What glvl-bench --list prints.
void Bind(Config& block, Scene* scene);

// A way of localizing frames: a glvl preset or the naive OpenCV baseline.
struct Method {
  // "sift", "sift-exhaustive", "naive-sift", "naive-sift-flann", "sift-no-altitude"
  std::string name;
  std::string preset;     // glvl preset, empty for the naive baseline
  std::string overrides;  // YAML merged over the preset (a retriever from another preset); "" none
  bool learned = false;   // uses plugins/dnn: brighton and turku-1m (and two on turku-native)
  bool naive = false;
  bool flann = false;     // naive baseline: approximate nearest neighbours
  bool altitude = true;   // give the localizer the altitude from meta.csv / EXIF
  bool heading = true;    // give it the heading (yaw_deg) from meta.csv / EXIF
  bool retrieval = true;  // has a retrieval stage (recall@K is measured)
  bool exhaustive = false;
  // The frames are tracked as a flight (LocalizeFlight with tracking); otherwise each is
  // localized cold.
  bool tracking = false;

  // A method names a preset, or is the naive baseline.
  bool IsValid(std::string* error) const;
};
// One method's block of bench/methods.yaml (libglvl/util/options.h); `name` is its key.
void Bind(Config& block, Method* method);

struct FrameRecord {
  std::string frame;
  bool success = false;
  double error_m = -1;      // against the scene's truth; -1 without a fix
  double error_alt_m = -1;  // against truth_alt, when the scene has one
  double sigma_m = 0;
  double time_s = 0;
  int inliers = 0;
  int candidates = 0;     // patches matched
  int correct_rank = -1;  // rank (1-based) of the first correct patch in the top 20, 0: none,
                          // -1: not measured
  std::string reason;
  int matches = 0;
  FixEvidence evidence;  // of a fix (rows cached before it was recorded: the defaults)
  // Integrity (rows cached before it was recorded: confidence -1). A fit the integrity check
  // rejected has success false, rejected true, and its confidence and fit_error_m.
  bool rejected = false;
  double confidence = -1;
  double pl_m = 0;
  double fit_error_m = -1;  // error of the fit, reported or rejected; -1 without one
  // Tracked rows: where the reported position came from (FixSource) and the error of the
  // frame's own map fix (-1: none or not searched).
  int source = 0;
  double map_error_m = -1;
};

struct RowResult {
  std::string scene;
  std::string method;
  std::string preset;
  int frames = 0;        // frames localized in this row
  int scene_frames = 0;  // frames in the scene (the row may use a subset)
  Summary summary;       // against the scene's truth
  bool has_alt = false;
  Summary summary_alt;        // against truth_alt
  double index_build_s = 0;   // PatchIndex::build_seconds() (naive: SIFT over the whole map)
  bool index_loaded = false;  // the index came from the cache (its build time is the stored one)
  double index_file_mb = 0;
  int patches = 0;
  double index_resolution_m = 0;
  int map_width = 0, map_height = 0;  // pixels (of the first part of a composite scene)
  int map_parts = 1;                  // maps of a composite scene
  double map_area_km2 = 0;            // all of them
  long map_features = 0;  // naive baseline: SIFT features on the map
  // The localizer's uncertainty model (LocalizerOptions) that made the row's sigma_m.
  double uncertainty_scale = 0;
  double uncertainty_floor_px = 0;
  std::vector<double> recall;  // at RecallK(), percent; empty: not applicable
  double wall_s = 0;           // the child's whole run
  std::string started;         // when the row ran, UTC, "2026-12-14 05:16"
  double load_before = 0;      // 1-minute load average when the row started and ended
  double load_after = 0;
  double peak_rss_mb = 0;  // the child's ru_maxrss, filled in by the driver
  std::vector<FrameRecord> records;

  void Save(const std::string& path) const;
  static RowResult Load(const std::string& path);
};

// The localizer configuration of a glvl method: its preset with its overrides.
Config MethodConfig(const Method& method);
// The method's config with every default filled in (the plugins' too), as YAML: what a row was
// made with, so that a preset written another way but resolving the same keeps its cached rows.
std::string ResolvedMethodYaml(const Method& method);

// Recall@K is measured at these K.
const std::vector<int>& RecallK();

// The scenes of options.scenes (bench/scenes.yaml) that the suite runs, in its order: a composite
// scene with the parts that were simulated, an optional one only with its data.
std::vector<Scene> Scenes(const SuiteOptions& options);
// Every method (bench/methods.yaml), and those a scene names.
std::vector<Method> Methods();
std::vector<Method> MethodsFor(const Scene& scene);
const Scene& FindScene(const std::vector<Scene>& scenes, const std::string& name);
Method FindMethod(const std::string& name);
// Throws std::invalid_argument unless `name` is a method of bench/methods.yaml, the message
// starting with `where` (the file and key that name it).
void RequireMethod(const std::string& name, const std::string& where);

// Simulates the scenes' flights and writes their maps (degraded, mosaics) where they are missing
// or were made with other options. Prints progress to stderr.
void PrepareScenes(const SuiteOptions& options);

// Runs one row (in the child process) and returns its result; progress on stderr.
RowResult RunRow(const SuiteOptions& options, const Scene& scene, const Method& method);

// 1-minute load average.
double LoadAverage();
// A row's timings were slowed by other work when the load average (its own process counts 1)
// exceeded this on the 2-core machine.
constexpr double kBusyLoad = 2.5;

}  // namespace glvl::bench
