// glvl-localize run: localize a folder of frames on a map and write fixes, track and plots.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <optional>
#include <sstream>
#include <system_error>

#include "apps/common/map_args.h"
#include "apps/localize/commands.h"
#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/localization/evaluation.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/tracking/flight.h"
#include "libglvl/tracking/tracker.h"
#include "libglvl/util/check.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"
#include "plugins/builtin_plugins.h"

namespace glvl::apps {
namespace {

namespace fs = std::filesystem;

struct RunArgs {
  MapArgs map;
  std::string frames, output, meta, camera, config, preset, truth, index;
  std::optional<double> map_accuracy, min_confidence;  // over the config's
  std::string prior;                                    // LAT,LON[,RADIUS_M]
  bool no_tracking = false;
  int threads = 0;  // 0: OpenCV's default (every core)
};

// --prior LAT,LON[,RADIUS_M] as the FrameMeta fields every frame starts from.
FrameMeta ParsePrior(const std::string& text) {
  FrameMeta meta;
  std::vector<double> values;
  std::istringstream parts(text);
  for (std::string part; std::getline(parts, part, ',');) {
    double value = 0;
    GLVL_CHECK_ARG(ParseDouble(part, &value),
                   "--prior '" << text << "': '" << part << "' is not a number");
    values.push_back(value);
  }
  GLVL_CHECK_ARG(values.size() == 2 || values.size() == 3,
                 "--prior '" << text << "': expected LAT,LON or LAT,LON,RADIUS_M");
  meta.prior_lat = values[0];
  meta.prior_lon = values[1];
  meta.prior_radius_m = values.size() == 3 ? values[2] : kDefaultPriorRadiusM;
  GLVL_CHECK_ARG(meta.HasValidPrior(),
                 "--prior '" << text << "': need |lat| <= 90, |lon| <= 180 and a radius > 0");
  return meta;
}

// Creates the output folder and checks that it can be written, so that a bad --output fails
// before any work rather than after it.
void PrepareOutput(const std::string& folder) {
  std::error_code error;
  fs::create_directories(folder, error);
  GLVL_CHECK_IO(!error, "cannot create the output folder '" << folder << "': " << error.message());
  const fs::path probe = fs::path(folder) / ".glvl-write-test";
  GLVL_CHECK_IO(std::ofstream(probe).good(),
                "the output folder '" << folder << "' is not writable");
  fs::remove(probe, error);
}

int Run(const RunArgs& args) {
  if (args.threads > 0) cv::setNumThreads(args.threads);
  RegisterBuiltinPlugins();
  const GeoMap map = args.map.Open();
  if (!map.missing_tiles().empty()) {
    std::cerr << "glvl-localize: " << map.missing_tiles().size() << " of " << map.tile_count()
              << " tiles are missing and left as holes: " << Join(map.missing_tiles()) << "\n";
  }
  const Config user = args.config.empty() ? Config() : Config::Load(args.config);
  Config config = ResolveConfig(user, args.preset);
  if (args.map_accuracy) config.Block("map").Set("accuracy_m", *args.map_accuracy);
  if (args.min_confidence) config.Block("integrity").Set("min_confidence", *args.min_confidence);
  if (args.no_tracking) config.Block("tracking").Set("enabled", false);
  Flight flight;
  flight.frames = ListFrames(args.frames);
  if (!args.camera.empty()) flight.camera = Camera::Load(args.camera);
  if (!args.meta.empty()) flight.metas = ReadFrameMetaCsv(args.meta);
  if (!args.prior.empty()) flight.defaults = ParsePrior(args.prior);
  flight.tracking = TrackingOptions::FromConfig(config);
  const std::map<std::string, LatLon> truth =
      args.truth.empty() ? std::map<std::string, LatLon>() : ReadTruthCsv(args.truth);
  PrepareOutput(args.output);  // before the index build, which can take minutes

  const bool interactive = ProgressBar::IsTerminal(2);
  ProgressBar index_bar(std::cerr, "index ", interactive);
  // Before a build (the first progress call), what it will do; the bar then shows the time left.
  bool announced = false;
  Localizer localizer(map, config, args.index, [&](std::size_t done, std::size_t total) {
    if (!announced) AnnounceIndexBuild(map, config, args.index);
    announced = true;
    index_bar.Update(done, total);
  });
  index_bar.Finish();
  localizer.config().Save((fs::path(args.output) / "config.yaml").string());
  if (!localizer.index_rebuild_reason().empty()) {
    std::cerr << "glvl-localize: index rebuilt, the file could not be used: "
              << localizer.index_rebuild_reason() << "\n";
  }
  if (localizer.index_loaded())
    std::cerr << "glvl-localize: index loaded from " << args.index << "\n";

  ProgressBar bar(std::cerr, "frames", interactive, "frames");
  std::vector<FrameResult> results =
      LocalizeFlight(localizer, flight, [&](std::size_t done, std::size_t total) {
        bar.Update(done, total, done < total ? fs::path(flight.frames[done]).filename().string()
                                             : std::string());
      });
  bar.Finish();
  const Summary summary = WriteRunOutputs(args.output, localizer, truth, &results);
  std::printf("%s", summary.ToTable().c_str());
  for (const FrameResult& result : results) {
    if (!result.fix.success) {
      std::printf("no fix  %s: %s\n", result.frame.c_str(), result.fix.reason.c_str());
    } else if (result.source == FixSource::kPredicted && !result.map_searched &&
               !result.map_fix.reason.empty()) {  // unreadable: the track guessed
      std::printf("predicted  %s: %s\n", result.frame.c_str(), result.map_fix.reason.c_str());
    }
  }
  std::printf("outputs in %s: fixes.csv track.geojson track.png config.yaml%s\n",
              args.output.c_str(), truth.empty() ? "" : " summary.json");
  return 0;
}

}  // namespace

std::function<int()> AddRunCommand(CLI::App* app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app->add_subcommand("run", "Localize a folder of frames on a map");
  args->map.AddTo(run);
  run->add_option("--frames", args->frames, "Folder of frames (.jpg, .png, .tif)")->required();
  run->add_option("--output", args->output, "Output folder (created)")->required();
  run->add_option("--meta", args->meta,
                  "CSV with column frame and any of rel_alt_m, yaw_deg, pitch_deg, roll_deg "
                  "(what the flight controller knows without GNSS); overrides EXIF/XMP");
  run->add_option("--camera", args->camera,
                  "Camera YAML: width, height, fx, fy, cx, cy [, k1, k2]; scaled to each frame's "
                  "size. Without it: EXIF FocalLengthIn35mmFilm, else a scale search");
  auto* config = run->add_option("--config", args->config,
                                 "Config YAML/JSON (detector, matcher, retriever, index, "
                                 "localizer, ransac, refinement blocks), merged over its "
                                 "'preset:' or the default preset");
  run->add_option("--preset", args->preset, "Named configuration (see 'glvl-localize presets')")
      ->excludes(config);
  run->add_option("--truth", args->truth,
                  "CSV frame,lat,lon of the ground point at each frame centre: only to score");
  run->add_option("--map-accuracy", args->map_accuracy,
                  "The map's own accuracy in metres (68% radius of its georeference error against "
                  "the world), added to every fix's sigma_m (map.accuracy_m). Default: 4 map "
                  "pixels, as for a satellite map older than the flight; 0 for frames rendered "
                  "from the map itself")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--min-confidence", args->min_confidence,
                  "Report a fix only when its confidence (probability it is within 5 m) is at "
                  "least this (integrity.min_confidence, default 0.9); 0 reports every fit")
      ->check(CLI::Range(0.0, 0.999999));
  run->add_option("--prior", args->prior,
                  "LAT,LON[,RADIUS_M]: a known position (the last GNSS fix before jamming): only "
                  "patches reaching within RADIUS_M (default 1000) of it are searched, and a fit "
                  "outside it is rejected. Per-frame priors: meta.csv columns prior_lat, "
                  "prior_lon, prior_sigma_m (radius 3 sigma), which take precedence. A prior of "
                  "at most 150 m (sigma 50) starts the track when the frame has an altitude, a "
                  "camera and a heading");
  run->add_option("--threads", args->threads,
                  "Threads for OpenCV's parallel loops (matching, DNN inference); default: every "
                  "core. The fixes do not depend on it")
      ->check(CLI::NonNegativeNumber);
  run->add_flag("--no-tracking", args->no_tracking,
               "Localize every frame cold, as a set of unordered photos (tracking.enabled: "
               "false). By default the frames are a flight in name order: a track follows them "
               "between map fixes (frame-to-frame motion, a filter, re-localization)");
  run->add_option("--index", args->index,
                  "Patch index file: loaded when it matches the map and config, else built and "
                  "saved there");
  run->footer(
      "Outputs: fixes.csv, track.geojson, track.png, config.yaml (resolved), and with --truth\n"
      "summary.json. Exit code 0 when the run completed, even if some frames got no fix.\n"
      "Each fix has sigma_m (68% radius), pl_m (protection level: exceeded with probability\n"
      "1e-3) and confidence; a fit below --min-confidence is a \"no fix\" with its reason.\n"
      "Tracking (the default): fixes.csv's lat, lon, sigma_m, success describe the track's\n"
      "estimate, `source` says where it comes from (map, odometry, predicted, prior, none), and\n"
      "map_lat, map_lon, map_sigma_m, map_status the frame's own map search (used, gated,\n"
      "not searched, no fix). A track whose sigma passes tracking.lost_sigma_m is lost and\n"
      "its search widens until a trusted map fix resumes it.\n"
      "Examples:\n"
      "  glvl-localize run --map data/brighton/map/odm_orthophoto.tif \\\n"
      "      --frames data/brighton/frames --truth data/brighton/truth.csv --output out/brighton\n"
      "  glvl-localize run --map old_satellite.tif --frames flight/ --map-accuracy 3 \\\n"
      "      --output out/flight   # a map known to 3 m: every sigma_m includes it\n"
      "  glvl-localize run --map region.tif --frames flight/ --prior 60.45,22.27,500 \\\n"
      "      --output out/flight   # search only within 500 m of the last GNSS fix\n"
      "  glvl-localize run --map tiles/map.csv --frames sim/frames --meta sim/meta.csv \\\n"
      "      --camera sim/camera.yaml --truth sim/truth.csv --preset orb --output out/sim\n");
  return [args]() { return Run(*args); };
}

}  // namespace glvl::apps
