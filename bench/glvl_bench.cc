// glvl-bench: the benchmark suite (accuracy, retrieval recall, scaling and speed tables).
//
// Prepares the scenes (simulated flights over the turku test tiles, the map degraded to 1 m/px,
// mosaics for the scaling study), runs every (scene, method) row in its own child process, so
// that rows do not share memory or caches and each row's peak RSS can be read with wait4(), and
// writes bench/results/<date>.md, <date>.json and two plots. See bench/README.md.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <thread>

#include "apps/common/allocator.h"
#include "bench/bench.h"
#include "bench/matcher_table.h"
#include "bench/report.h"
#include "bench/scene_maps.h"
#include "libglvl/localization/presets.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/strings.h"
#include "libglvl/util/timer.h"

namespace glvl::bench {

void Bind(Config& block, RunInfo* info) {
  block.Read("commit", &info->commit);
  block.Read("cpu", &info->cpu);
  block.Read("cores", &info->cores);
  block.Read("opencv", &info->opencv);
  block.Read("wall_s", &info->wall_s);
  block.Read("load_start", &info->load_start);
  block.Read("load_end", &info->load_end);
}

namespace {

namespace fs = std::filesystem;

#ifndef GLVL_BENCH_SOURCE_DIR
#define GLVL_BENCH_SOURCE_DIR "."
#endif

std::string Today() {
  const std::time_t now = std::time(nullptr);
  char buffer[16];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%d", std::localtime(&now));
  return buffer;
}

std::string Command(const std::string& command) {
  std::string out;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[256];
    while (fgets(buffer, sizeof(buffer), pipe)) out += buffer;
    pclose(pipe);
  }
  return Trim(out);
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return Trim(line.substr(line.find(':') + 1));
  }
  return "unknown CPU";
}

// Runs this program again with `extra` arguments; returns its exit code and peak RSS (MB).
int RunChild(const std::vector<std::string>& args, const std::vector<std::string>& extra,
             double* peak_rss_mb) {
  std::vector<std::string> all = args;
  all.insert(all.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& arg : all) argv.push_back(arg.data());
  argv.push_back(nullptr);
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("glvl-bench: fork");
    return -1;
  }
  if (pid == 0) {
    execv("/proc/self/exe", argv.data());
    std::perror("glvl-bench: exec");
    _exit(127);
  }
  int status = 0;
  struct rusage usage {};
  if (wait4(pid, &status, 0, &usage) < 0) {
    std::perror("glvl-bench: wait4");
    return -1;
  }
  if (peak_rss_mb) *peak_rss_mb = usage.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}


// The run information of the last run, for --report-only.
void SaveRunInfo(const RunInfo& info, const std::string& path) { WriteOptions(info).Save(path); }

RunInfo LoadRunInfo(const std::string& path) {
  Config config = Config::Load(path);
  RunInfo info;
  Bind(config, &info);
  return info;
}

// What a cached row must have been made with to be reused.
std::string RowSignature(const SuiteOptions& options, const Method& method) {
  return options.Signature() + "\n" +
         (method.preset.empty() ? "naive" : ResolvedMethodYaml(method)) +
         (method.tracking ? "tracking: on\n" : "");
}

std::string RowsDir(const SuiteOptions& options) {
  return options.work + (options.quick ? "/quick/rows" : "/rows");
}

bool Selected(const SuiteOptions& options, const std::string& id) {
  if (options.only.empty()) return true;
  for (const std::string& pattern : options.only) {
    // "scene:method$" is that row alone; otherwise any row containing the pattern.
    const bool exact = !pattern.empty() && pattern.back() == '$';
    const std::string body = exact ? pattern.substr(0, pattern.size() - 1) : pattern;
    if (exact ? id == body : id.find(body) != std::string::npos) return true;
  }
  return false;
}

// True when the cached row at `path` exists and was made with `signature` (its .signature file).
bool CachedRowMatches(const std::string& path, const std::string& signature) {
  const std::string signature_path = path + ".signature";
  if (!fs::exists(path) || !fs::exists(signature_path)) return false;
  std::ifstream in(signature_path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str() == signature;
}

// The command line: the suite's options, the driver's flags and the child modes' arguments.
struct CommandLine {
  SuiteOptions options;
  bool no_scaling = false, no_crossdate = false, report_only = false;
  std::string child_row, child_matcher, child_out;
  bool child_prepare = false;
  bool list = false;
};

void AddOptions(CLI::App& app, CommandLine* cl) {
  SuiteOptions& options = cl->options;
  app.add_option("--root", options.root, "Repository root (data/brighton)")->capture_default_str();
  app.add_option("--data", options.data,
                 "Shared data folder with turku/ (default ROOT/../shared/data)");
  app.add_option("--work", options.work, "Cache folder (default ROOT/bench/work)");
  app.add_option("--results", options.results, "Results folder (default ROOT/bench/results)");
  app.add_option("--date", options.date, "Date in the results' file names")->capture_default_str();
  app.add_flag("--quick", options.quick,
               "Development run: 12 frames per simulated scene, 4 for exhaustive rows, smaller "
               "scaling rows; results named <date>-quick");
  app.add_option("--frames", options.frames, "Frames per simulated scene")->capture_default_str();
  app.add_option("--exhaustive-frames", options.exhaustive_frames,
                 "Frames (evenly spaced) of the exhaustive rows")
      ->capture_default_str();
  app.add_option("--scaling-frames", options.scaling_frames,
                 "Frames of the scaling study's retrieval rows")
      ->capture_default_str();
  app.add_option("--scaling-exhaustive-frames", options.scaling_exhaustive_frames,
                 "Frames of the scaling study's exhaustive rows")
      ->capture_default_str();
  app.add_flag("--no-scaling", cl->no_scaling, "Skip the scaling study (and its 16x, 64x indexes)");
  app.add_flag("--region", options.region,
               "Add the region-scale row: 44 x 44 copies of the 1 m/px map (about 1,000 km2, "
               "sift only; about an hour to build, 3.4 GB of map and 12 GB of index on disk); "
               "run it twice for the memory of a run that loads the index");
  app.add_flag("--no-crossdate", cl->no_crossdate,
               "Skip the cross-date scenes (xBD, Joplin) and the matcher table (SRIF, Akagi)");
  app.add_option("--crossdate-tile-frames", options.crossdate_tile_frames,
                 "Frames per xBD tile of the cross-date scene")
      ->capture_default_str();
  app.add_option("--crossdate-frames", options.crossdate_frames,
                 "Frames of the Joplin cross-date flight")
      ->capture_default_str();
  app.add_option("--sequential-frames", options.sequential_frames,
                 "Frames per xBD tile of the sequential (tracking) flights")
      ->capture_default_str();
  app.add_option("--only", options.only,
                 "Run only rows whose 'scene:method' contains one of these (ending in '$': is "
                 "it); other rows are taken from an earlier run's cache when it matches")
      ->delimiter(',');
  app.add_flag("--reuse", options.reuse,
               "Take every row whose cached result matches (same options and preset) instead of "
               "running it again");
  app.add_flag("--report-only", cl->report_only,
               "Write the results from the cached rows and run information of the last run, "
               "running nothing (after editing the closing note, say)");
  app.add_option("--notes", options.notes,
                 "Markdown appended as the closing note (default ROOT/bench/closing_note.md)");
  app.add_option("--scenes", options.scenes,
                 "Scene file: the scenes, their flights and methods (default "
                 "ROOT/bench/scenes.yaml)");
  app.add_option("--dump-retrieval", options.dump_retrieval,
                 "Write each row's retrieval stage, for the rows that run and rank by global "
                 "descriptors, into DIR/<scene>-<method>/: patches.npy and queries.npy (float32, "
                 "as the index ranks), frames.json (the patches holding each frame's centre, the "
                 "ranking); bench/retrieval_study.py ranks a dump with FAISS's indexes")
      ->type_name("DIR");
  app.add_flag("--list", cl->list,
               "Print the scenes (every field, as YAML) and the methods each runs, and exit; "
               "a scene whose flight was not simulated yet may be missing");
  app.add_option("--child-row", cl->child_row)->group("");
  app.add_option("--child-matcher", cl->child_matcher)->group("");
  app.add_option("--child-out", cl->child_out)->group("");
  app.add_flag("--child-prepare", cl->child_prepare)->group("");
  app.footer(
      "Examples:\n"
      "  make bench                               # the whole suite (about 90 min on 2 cores)\n"
      "  build/bench/glvl-bench --quick           # a smaller run for development\n"
      "  build/bench/glvl-bench --only turku-native:sift,turku-native:naive  # rerun rows\n"
      "  build/bench/glvl-bench --only 'scale-64x:sift$'  # that row, not sift-exhaustive\n"
      "  build/bench/glvl-bench --region --only 'scale-1936x:sift$' --dump-retrieval /tmp/dump\n"
      "  /usr/bin/python3 bench/retrieval_study.py /tmp/dump/scale-1936x-sift  # FAISS on it\n");
}

// Parses the command line into *cl and fills the defaults; an exit code when it is done (help,
// an error), else -1.
int ParseCommandLine(int argc, char** argv, CommandLine* cl) {
  CLI::App app(
      "glvl-bench: the glvl benchmark suite. Localizes brighton, simulated turku flights and "
      "cross-date flights (xBD, Joplin) with every preset and a naive OpenCV baseline, scores "
      "matchers on cross-date pairs (SRIF, Akagi), measures retrieval recall and how time grows "
      "with the map, and writes RESULTS/<date>.md, <date>.json and plots.",
      "glvl-bench");
  SuiteOptions& options = cl->options;
  options.root = GLVL_BENCH_SOURCE_DIR;
  options.date = Today();
  AddOptions(app, cl);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (options.data.empty()) options.data = options.root + "/../shared/data";
  if (options.work.empty()) options.work = options.root + "/bench/work";
  if (options.results.empty()) options.results = options.root + "/bench/results";
  if (options.scenes.empty()) options.scenes = options.root + "/bench/scenes.yaml";
  if (options.notes.empty()) options.notes = options.root + "/bench/closing_note.md";
  options.scaling = !cl->no_scaling;
  options.crossdate = !cl->no_crossdate;
  if (options.quick) {
    if (!app.count("--crossdate-tile-frames")) options.crossdate_tile_frames = 1;
    if (!app.count("--crossdate-frames")) options.crossdate_frames = 10;
    if (!app.count("--frames")) options.frames = 12;
    if (!app.count("--exhaustive-frames")) options.exhaustive_frames = 4;
    if (!app.count("--scaling-frames")) options.scaling_frames = 6;
    if (!app.count("--scaling-exhaustive-frames")) options.scaling_exhaustive_frames = 2;
  }
  return -1;
}

// The plan: every scene's fields and the methods it runs, as YAML.
std::string ListScenes(const std::vector<Scene>& scenes) {
  Config list;
  for (const Scene& scene : scenes) {
    Config block = list.Block(scene.name);
    Scene copy = scene;
    Bind(block, &copy);
  }
  return list.ToYaml();
}

// What a scene's rows depend on besides the method and the suite's options: its fields (not its
// methods, so that adding one keeps the others' rows) and the marker each of its written maps and
// simulated flights was made with (scene_maps.cc, scenes.cc), so that a scene edited in the
// scene file, a flight simulated with other options or a map written another way reruns its rows.
std::string SceneSignature(const Scene& scene) {
  Config block;
  Scene copy = scene;
  copy.methods.clear();
  Bind(block, &copy);
  std::string signature = block.ToYaml();
  const auto add_marker = [&signature](const std::string& marker) {
    if (fs::is_regular_file(marker)) signature += "# " + marker + "\n" + ReadText(marker);
  };
  const auto add_markers = [&add_marker](const Scene& s) {
    if (!s.map.empty()) add_marker(s.map + ".txt");
    if (s.simulated) {
      add_marker(fs::path(s.frames).parent_path().string() + "/bench-simulation.yaml");
    }
  };
  add_markers(scene);
  for (const Scene& part : scene.parts) add_markers(part);
  return signature;
}

// A child process's work (preparing the scenes, one row, one matcher row); false when this is
// the driver.
bool RunChildMode(const CommandLine& cl) {
  const SuiteOptions& options = cl.options;
  if (cl.list) {
    std::cout << ListScenes(Scenes(options));
    return true;
  }
  if (cl.child_prepare) {
    PrepareScenes(options);
    return true;
  }
  if (!cl.child_row.empty()) {
    const std::size_t colon = cl.child_row.find(':');
    const std::vector<Scene> scenes = Scenes(options);
    const Scene& scene = FindScene(scenes, cl.child_row.substr(0, colon));
    const Method method = FindMethod(cl.child_row.substr(colon + 1));
    RunRow(options, scene, method).Save(cl.child_out);
    return true;
  }
  if (!cl.child_matcher.empty()) {
    const std::size_t colon = cl.child_matcher.find(':');
    for (const PairSet& set : MatcherPairSets(options)) {
      if (set.name == cl.child_matcher.substr(0, colon)) {
        SaveMatcherRow(RunMatcherRow(set, FindMethod(cl.child_matcher.substr(colon + 1))),
                       cl.child_out);
        return true;
      }
    }
    GLVL_THROW_ARG("unknown pair set in '" << cl.child_matcher << "'");
  }
  return false;
}

// The machine and the commit the run is on.
RunInfo StartRunInfo(const SuiteOptions& options) {
  RunInfo info;
  info.load_start = LoadAverage();
  info.cpu = CpuModel();
  info.cores = static_cast<int>(std::thread::hardware_concurrency());
  info.opencv = CV_VERSION;
  info.commit = Command("git -C '" + options.root + "' rev-parse --short HEAD");
  if (!Command("git -C '" + options.root + "' status --porcelain -- libglvl plugins").empty()) {
    info.commit += " + uncommitted changes to libglvl or plugins";
  }
  return info;
}

// Every (scene, method) row: run in a child process when selected, else from the cache.
std::vector<RowResult> RunRows(const SuiteOptions& options, const std::vector<Scene>& scenes,
                               const std::vector<std::string>& args, int* failures) {
  struct Planned {
    const Scene* scene;
    Method method;
  };
  std::vector<Planned> plan;
  for (const Scene& scene : scenes) {
    for (const Method& method : MethodsFor(scene)) plan.push_back({&scene, method});
  }
  fs::create_directories(RowsDir(options));
  std::vector<RowResult> rows;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const Scene& scene = *plan[i].scene;
    const Method& method = plan[i].method;
    const std::string id = scene.name + ":" + method.name;
    const std::string path = RowsDir(options) + "/" + scene.name + "__" + method.name + ".yaml";
    const std::string signature_path = path + ".signature";
    const std::string signature = RowSignature(options, method) + SceneSignature(scene);
    const auto cached = [&] { return CachedRowMatches(path, signature); };
    const bool run = Selected(options, id) && !(options.reuse && cached());
    if (!run) {
      if (cached()) {
        rows.push_back(RowResult::Load(path));
        std::cerr << "glvl-bench: [" << i + 1 << "/" << plan.size() << "] " << id
                  << ": from the cache\n";
      }
      continue;
    }
    std::cerr << "glvl-bench: [" << i + 1 << "/" << plan.size() << "] " << id << "\n";
    fs::remove(path);
    double peak_rss_mb = 0;
    const int code = RunChild(args, {"--child-row", id, "--child-out", path}, &peak_rss_mb);
    if (code != 0 || !fs::exists(path)) {
      std::cerr << "glvl-bench: row " << id << " failed (exit code " << code << ")\n";
      ++*failures;
      continue;
    }
    RowResult row = RowResult::Load(path);
    row.peak_rss_mb = peak_rss_mb;
    row.Save(path);
    std::ofstream(signature_path) << signature;
    const Summary& s = row.summary;
    std::fprintf(stderr,
                 "glvl-bench: %s: %d frames, localized %d, median %.2f m, ALE %.2f m, within 5 m "
                 "%.1f%%, %.3f s/frame median, index %.1f s%s, peak %.0f MB, load %.1f\n",
                 id.c_str(), row.frames, s.localized, s.median_m, s.ale_m, s.within_5m_pct,
                 s.median_time_s, row.index_build_s, row.index_loaded ? " (cached)" : "",
                 row.peak_rss_mb, row.load_after);
    rows.push_back(row);
  }
  return rows;
}

// The matcher table: one child per (pair set, method), cached like the rows.
std::vector<MatcherRow> RunMatcherRows(const SuiteOptions& options,
                                       const std::vector<PairSet>& pair_sets,
                                       const std::vector<std::string>& args, int* failures) {
  std::vector<MatcherRow> matcher_rows;
  for (const PairSet& set : pair_sets) {
    for (const Method& method : MatcherMethods()) {
      const std::string id = "matcher-" + set.name + ":" + method.name;
      const std::string path = RowsDir(options) + "/" + set.name + "__" + method.name + ".yaml";
      const std::string signature_path = path + ".signature";
      const std::string signature = RowSignature(options, method);
      const auto cached = [&] { return CachedRowMatches(path, signature); };
      if (!Selected(options, id) || (options.reuse && cached())) {
        if (cached()) matcher_rows.push_back(LoadMatcherRow(path));
        continue;
      }
      std::cerr << "glvl-bench: " << id << "\n";
      fs::remove(path);
      const int code =
          RunChild(args, {"--child-matcher", set.name + ":" + method.name, "--child-out", path},
                   nullptr);
      if (code != 0 || !fs::exists(path)) {
        std::cerr << "glvl-bench: " << id << " failed (exit code " << code << ")\n";
        ++*failures;
        continue;
      }
      std::ofstream(signature_path) << signature;
      const MatcherRow row = LoadMatcherRow(path);
      std::fprintf(stderr,
                   "glvl-bench: %s: %d pairs, %.1f matches (%.1f correct), corners within 5 px "
                   "%.1f%%, within 10 px %.1f%%, %.3f s per pair\n",
                   id.c_str(), row.pairs, row.matches_mean, row.correct_mean, row.solved_5px_pct,
                   row.solved_10px_pct, row.time_median_s);
      matcher_rows.push_back(row);
    }
  }
  return matcher_rows;
}

int Main(int argc, char** argv) {
  CommandLine cl;
  if (const int code = ParseCommandLine(argc, argv, &cl); code >= 0) return code;
  if (RunChildMode(cl)) return 0;
  SuiteOptions& options = cl.options;

  // The driver.
  Timer wall;
  const std::string run_info_path = RowsDir(options) + "/run.yaml";
  RunInfo info = StartRunInfo(options);
  const std::vector<std::string> args(argv, argv + argc);
  if (cl.report_only) {
    options.reuse = true;
    options.only = {"(none)"};
  }
  std::cerr << "glvl-bench: preparing scenes in " << options.work << "\n";
  if (!cl.report_only && RunChild(args, {"--child-prepare"}, nullptr) != 0) {
    std::cerr << "glvl-bench: preparing the scenes failed\n";
    return 1;
  }
  const std::vector<Scene> scenes = Scenes(options);
  int failures = 0;
  const std::vector<RowResult> rows = RunRows(options, scenes, args, &failures);
  std::vector<PairSet> pair_sets;
  if (options.crossdate) pair_sets = MatcherPairSets(options);
  const std::vector<MatcherRow> matcher_rows =
      RunMatcherRows(options, pair_sets, args, &failures);
  info.wall_s = wall.Seconds();
  info.load_end = LoadAverage();
  if (cl.report_only && fs::exists(run_info_path)) {
    info = LoadRunInfo(run_info_path);
  } else if (!cl.report_only) {
    SaveRunInfo(info, run_info_path);
  }
  const std::string report = WriteReport(options, info, scenes, rows, pair_sets, matcher_rows);
  std::cout << "\n"
            << HeadlineTable(scenes, rows) << "\nglvl-bench: wrote " << report
            << " (and .json, -errors.png, -scaling.png) in " << std::lround(info.wall_s) << " s\n";
  return failures == 0 ? 0 : 1;
}

}  // namespace
}  // namespace glvl::bench

int main(int argc, char** argv) {
  glvl::apps::TuneToolAllocator();  // as the tools run, so that the timings are theirs
  try {
    return glvl::bench::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "glvl-bench: error: " << e.what() << "\n";
    return 2;
  }
}
