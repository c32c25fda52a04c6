// glvl-simulate: render a simulated drone flight over a geo-referenced map, with exact truth.
#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/common/map_args.h"
#include "libglvl/simulation/simulator.h"
#include "libglvl/util/check.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"

namespace {

// Parses "A,B,..." into exactly `count` numbers.
std::vector<double> ParseNumbers(const std::string& option, const std::string& text,
                                 std::size_t count) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    double value = 0;
    GLVL_CHECK_ARG(glvl::ParseDouble(glvl::Trim(item), &value),
                   option << " '" << text << "': '" << item << "' is not a number");
    values.push_back(value);
  }
  GLVL_CHECK_ARG(values.size() == count,
                 option << " '" << text << "': expected " << count << " comma-separated numbers");
  return values;
}

struct Args {
  glvl::apps::MapArgs map;
  std::string output;
  std::string preset = "realistic";
  std::string config;
  int frames = 0;
  int seed = 0;
  std::string altitude;
  std::string path;
  std::string waypoints;
  std::string heading;
  double heading_deg = 0;
  double max_tilt = -1;
  double hfov = 0;
  std::string size;
  std::string area;
  bool meta_heading = false;
  double degrade_resolution = -1;
  bool quiet = false;
};

// Preset, then the --config file over it, then the command-line options over both; messages name
// the sources ("command line (over run.yaml (over preset 'realistic'))").
glvl::Config BuildConfig(const Args& args, const CLI::App& app) {
  glvl::Config config = glvl::SimulationPreset(args.preset);
  if (!args.config.empty()) config.Merge(glvl::Config::Load(args.config));
  glvl::Config overrides;
  // Blocks are created only when an option sets something in them.
  const auto flight = [&overrides]() { return overrides.Block("flight"); };
  const auto camera = [&overrides]() { return overrides.Block("camera"); };
  if (app.count("--frames")) flight().Set("frames", args.frames);
  if (app.count("--seed")) overrides.Set("seed", args.seed);
  if (!args.altitude.empty()) {
    const std::vector<double> range = ParseNumbers("--altitude", args.altitude, 2);
    flight().Set("altitude_min_m", range[0]);
    flight().Set("altitude_max_m", range[1]);
  }
  if (!args.path.empty()) flight().Set("path", args.path);
  if (!args.waypoints.empty()) {
    flight().Set("waypoints", args.waypoints);
    if (args.path.empty()) flight().Set("path", std::string("waypoints"));
  }
  if (!args.heading.empty()) flight().Set("heading", args.heading);
  if (app.count("--heading-deg")) {
    flight().Set("heading_deg", args.heading_deg);
    if (args.heading.empty()) flight().Set("heading", std::string("fixed"));
  }
  if (app.count("--max-tilt")) flight().Set("max_tilt_deg", args.max_tilt);
  if (!args.area.empty()) flight().Set("area", ParseNumbers("--area", args.area, 4));
  if (app.count("--hfov")) {
    camera().Set("hfov_deg", args.hfov);
    camera().Set("fx", 0.0);
    camera().Set("fy", 0.0);
  }
  if (!args.size.empty()) {
    int width = 0, height = 0;
    char x = 0, rest = 0;
    std::stringstream text(args.size);
    GLVL_CHECK_ARG((text >> width >> x >> height) && (x == 'x' || x == 'X') && !(text >> rest),
                   "--size '" << args.size << "': expected WIDTHxHEIGHT, e.g. 1024x768");
    camera().Set("width", width);
    camera().Set("height", height);
  }
  if (args.meta_heading) overrides.Block("meta").Set("heading", true);
  if (app.count("--degrade-map-resolution")) {
    overrides.Block("map_degradation").Set("resolution_m", args.degrade_resolution);
  }
  config.Merge(glvl::Config::Parse(overrides.ToYaml(), "command line"));
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "glvl-simulate: render a simulated drone flight over a geo-referenced map, with exact "
      "ground truth (frames/, truth.csv, meta.csv, camera.yaml, config.yaml, map.tif)",
      "glvl-simulate");
  Args args;
  args.map.AddTo(&app);
  app.add_option("--output,-o", args.output, "Output folder (created when missing)")->required();
  app.add_option("--preset", args.preset,
                 "Named scenario under the other options: " +
                     glvl::Join(glvl::SimulationPresetNames(), ", ") +
                     " (clean: no effects, no tilt; realistic: the defaults; hard: strong "
                     "photometric change, change since the map, tilt up to 15 deg)")
      ->capture_default_str();
  app.add_option("--config", args.config,
                 "YAML or JSON config over the preset: blocks camera, flight, imaging, change, "
                 "map_degradation, meta and seed (the keys of the config.yaml a run writes)");
  app.add_option("--frames", args.frames, "Number of frames (flight.frames)");
  app.add_option("--seed", args.seed, "Random seed: the same seed gives the same bytes");
  app.add_option("--altitude", args.altitude,
                 "Height above ground MIN,MAX in metres (flight.altitude_min_m, altitude_max_m)");
  app.add_option("--path", args.path, "Flight path: lawnmower, random_walk or waypoints");
  app.add_option("--waypoints", args.waypoints,
                 "Waypoints CSV with columns lat,lon and optionally alt_m (implies --path "
                 "waypoints)");
  app.add_option("--heading", args.heading,
                 "Camera heading: track (along the flight), fixed or random");
  app.add_option("--heading-deg", args.heading_deg,
                 "Heading for --heading fixed, degrees clockwise from north (implies fixed)");
  app.add_option("--max-tilt", args.max_tilt,
                 "Largest tilt of the optical axis from nadir, degrees (flight.max_tilt_deg)");
  app.add_option("--area", args.area,
                 "Area to fly over: MIN_LAT,MIN_LON,MAX_LAT,MAX_LON (WGS 84 degrees)");
  app.add_option("--size", args.size, "Frame size WIDTHxHEIGHT in pixels (camera.width, height)");
  app.add_option("--hfov", args.hfov, "Horizontal field of view, degrees (camera.hfov_deg)");
  app.add_flag("--meta-heading", args.meta_heading,
               "Also write the heading (yaw_deg) to meta.csv, as a compass would give it");
  app.add_option("--degrade-map-resolution", args.degrade_resolution,
                 "Write map.tif, the map resampled to this many metres per pixel, for the "
                 "localizer (map_degradation.resolution_m; blur and colour grade via --config)");
  app.add_flag("--quiet,-q", args.quiet, "No progress line");
  app.footer(
      "Options on the command line override the --config file, which overrides the preset.\n"
      "Examples:\n"
      "  glvl-simulate --map ../shared/data/turku/tiles/map.csv --output sim/turku --frames 50\n"
      "  glvl-simulate --map data/brighton/map/odm_orthophoto.tif --output sim/brighton \\\n"
      "      --size 320x240 --altitude 25,30 --path random_walk --preset clean\n"
      "  glvl-simulate --map ortho.tif --output sim/hard --preset hard --seed 7 \\\n"
      "      --degrade-map-resolution 1.0 --meta-heading\n"
      "  glvl-simulate --map ortho.tif --output sim/route --waypoints route.csv --heading track\n"
      "  glvl-simulate --map ortho.tif --output sim/custom --config sim/turku/config.yaml\n");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    glvl::Config config = BuildConfig(args, app);
    const glvl::SimulationOptions options = glvl::SimulationOptions::FromConfig(config);
    const glvl::GeoMap map = args.map.Open();
    glvl::ProgressBar bar(std::cerr, "simulate", glvl::ProgressBar::IsTerminal(2));
    glvl::ProgressCallback progress;
    if (!args.quiet) {
      progress = [&bar](std::size_t done, std::size_t total) { bar.Update(done, total); };
    }
    const glvl::SimulationReport report = glvl::Simulate(map, options, args.output, progress);
    if (!args.quiet) bar.Finish();
    std::cout << "wrote " << args.output << ": " << report.BriefReport() << "\n";
    if (report.path_ended) {
      std::cout << "note: the waypoints path ended after " << report.frames << " of "
                << options.flight.frames << " frames\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "glvl-simulate: error: " << e.what() << "\n";
    return 2;
  }
}
