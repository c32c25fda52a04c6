// The benchmark's scenes and their preparation: simulated flights over the turku test region
// (the degraded map and the mosaics of the scaling study: scene_maps.cc), and the cross-date
// flights (frames rendered from one date of the shared crossdate pairs, searched on
// the other).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <opencv2/core.hpp>
#include <sstream>

#include "bench/bench.h"
#include "bench/scene_files.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/georef/raster_writer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/simulation/map_degradation.h"
#include "libglvl/simulation/simulation_options.h"
#include "libglvl/simulation/simulator.h"
#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"

namespace glvl::bench {

std::string TurkuTiles(const SuiteOptions& options) {
  return options.data + "/turku/tiles/map.csv";
}
std::string DegradedMapPath(const SuiteOptions& options) {
  return options.work + "/maps/turku-1m.tif";
}
std::string MosaicPath(const SuiteOptions& options, int copies) {
  return copies == 1 ? DegradedMapPath(options)
                     : options.work + "/maps/turku-1m-x" + std::to_string(copies) + ".tif";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  GLVL_CHECK_IO(out.good(), "cannot write '" << path << "'");
}

namespace {

namespace fs = std::filesystem;


// The test region: the bounding box of tiles sat_map_00 ... sat_map_05 in map.csv,
// [min_lat, min_lon, max_lat, max_lon]. The learned-encoder work trains on the other tiles.
std::vector<double> TestRegion(const SuiteOptions& options) {
  const CsvTable table = CsvTable::Read(TurkuTiles(options));
  const int name = table.Column({"filename"});
  const int top = table.Column({"top_left_lat"});
  const int left = table.Column({"top_left_lon"});
  const int bottom = table.Column({"bottom_right_lat"});
  const int right = table.Column({"bottom_right_long", "bottom_right_lon"});
  std::vector<double> box = {90, 180, -90, -180};
  int found = 0;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const std::string file = table.Text(row, name);
    bool test_tile = false;
    for (int tile = 0; tile <= 5; ++tile) {
      if (file == "sat_map_0" + std::to_string(tile) + ".png") test_tile = true;
    }
    if (!test_tile) continue;
    ++found;
    box[0] = std::min(box[0], table.Number(row, bottom));
    box[1] = std::min(box[1], table.Number(row, left));
    box[2] = std::max(box[2], table.Number(row, top));
    box[3] = std::max(box[3], table.Number(row, right));
  }
  GLVL_CHECK_ARG(found == 6, TurkuTiles(options)
                                 << ": expected tiles sat_map_00 ... 05, found " << found);
  return box;
}

// The simulation options of a simulated scene.
SimulationOptions SimulationFor(const SuiteOptions& options, const std::string& scene) {
  const std::vector<double> area = TestRegion(options);
  Config config;
  Config overrides;
  Config flight = overrides.Block("flight");
  // A compass heading, as a flight controller without GNSS reports it: the learned detectors
  // turn frames north up with it (SIFT and ORB ignore it).
  Config meta = overrides.Block("meta");
  meta.Set("heading", true);
  meta.Set("heading_noise_deg", 5.0);
  flight.Set("frames", options.frames);
  flight.Set("area", area);
  if (scene == "turku") {
    config = SimulationPreset("realistic");
    overrides.Set("seed", 1);
  } else {
    // The hard preset tilts up to 15 deg: below 110 m the footprint still fits the 345 m tall
    // test region.
    config = SimulationPreset("hard");
    flight.Set("altitude_min_m", 70.0);
    flight.Set("altitude_max_m", 110.0);
    overrides.Set("seed", 2);
  }
  config.Merge(Config::Parse(overrides.ToYaml(), "glvl-bench"));
  return SimulationOptions::FromConfig(config);
}

// Renders the flight `simulation` over `map_path` into `dir` unless the frames there were made
// with the same options.
void SimulateFlight(const std::string& label, const std::string& map_path,
                    const SimulationOptions& simulation, const std::string& dir) {
  const std::string signature = "map: " + map_path + "\n" + simulation.ToConfig().ToYaml();
  const std::string marker = dir + "/bench-simulation.yaml";
  if (fs::exists(marker) && ReadText(marker) == signature) {
    std::cerr << "glvl-bench: " << label << ": simulated frames in " << dir << " are current\n";
    return;
  }
  const GeoMap map = GeoMap::Open(map_path);
  ProgressBar bar(std::cerr, "simulate " + label, ProgressBar::IsTerminal(2));
  const SimulationReport report = glvl::Simulate(
      map, simulation, dir, [&](std::size_t done, std::size_t total) { bar.Update(done, total); });
  bar.Finish();
  std::cerr << "glvl-bench: simulated " << dir << ": " << report.BriefReport() << "\n";
  WriteText(marker, signature);
}

void Simulate(const SuiteOptions& options, const std::string& scene) {
  SimulateFlight("scene " + scene, TurkuTiles(options), SimulationFor(options, scene),
                 options.SimDir() + "/" + scene);
}

// ---- cross-date scenes --------------------------------------------------------------------------

std::string CrossDateDir(const SuiteOptions& options) { return options.data + "/crossdate"; }

// An xBD tile: the same 460 m square before (pre, the map) and after (post, the frames) the fire.
struct XbdTile {
  std::string name;  // "santa-rosa-wildfire_00000012"
  std::string pre, post;
};

std::vector<XbdTile> XbdTiles(const SuiteOptions& options) {
  const std::string dir = CrossDateDir(options) + "/xbd_santa_rosa";
  std::vector<XbdTile> tiles;
  if (!fs::is_directory(dir)) return tiles;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string file = entry.path().filename().string();
    const std::string suffix = "_pre.tif";
    if (file.size() <= suffix.size() ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    XbdTile tile;
    tile.name = file.substr(0, file.size() - suffix.size());
    tile.pre = entry.path().string();
    tile.post = dir + "/" + tile.name + "_post.tif";
    if (fs::exists(tile.post)) tiles.push_back(tile);
  }
  std::sort(tiles.begin(), tiles.end(),
            [](const XbdTile& a, const XbdTile& b) { return a.name < b.name; });
  return tiles;
}

// A cross-date flight: the realistic preset (mild photometric effects and change on top of the
// real change between the dates), a random walk that steers around the map's holes, a compass
// heading with 5 degrees of noise in meta.csv, `spacing_s` seconds between frames at 12 m/s.
SimulationOptions CrossDateSimulation(int frames, double spacing_s, int seed) {
  Config config = SimulationPreset("realistic");
  Config overrides;
  overrides.Set("seed", seed);
  Config flight = overrides.Block("flight");
  flight.Set("frames", frames);
  flight.Set("path", std::string("random_walk"));
  flight.Set("frame_interval_s", spacing_s);
  Config meta = overrides.Block("meta");
  meta.Set("heading", true);
  meta.Set("heading_noise_deg", 5.0);
  config.Merge(Config::Parse(overrides.ToYaml(), "glvl-bench"));
  return SimulationOptions::FromConfig(config);
}

std::string XbdSimDir(const SuiteOptions& options, const XbdTile& tile) {
  return options.SimDir() + "/xbd/" + tile.name;
}

// Frames of every xBD tile rendered from its post-fire image, 72 m apart. A tile whose post image
// has no room for a footprint (its holes) is skipped, the reason in its folder's skipped.txt.
void SimulateXbd(const SuiteOptions& options) {
  const std::vector<XbdTile> tiles = XbdTiles(options);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const std::string dir = XbdSimDir(options, tiles[i]);
    const SimulationOptions simulation =
        CrossDateSimulation(options.crossdate_tile_frames, 6.0, 100 + static_cast<int>(i));
    const std::string skipped = dir + "/skipped.txt";
    const std::string signature = "map: " + tiles[i].post + "\n" + simulation.ToConfig().ToYaml();
    if (fs::exists(skipped) && ReadText(skipped).rfind(signature, 0) == 0) continue;
    try {
      SimulateFlight("xbd " + tiles[i].name, tiles[i].post, simulation, dir);
      fs::remove(skipped);
    } catch (const std::exception& e) {
      fs::create_directories(dir);
      WriteText(skipped, signature + "# " + e.what() + "\n");
      std::cerr << "glvl-bench: xbd " << tiles[i].name << ": skipped: " << e.what() << "\n";
    }
  }
}

std::string JoplinDir(const SuiteOptions& options) { return CrossDateDir(options) + "/joplin"; }

void SimulateJoplin(const SuiteOptions& options) {
  if (!fs::exists(JoplinDir(options) + "/joplin_post.tif")) return;
  SimulateFlight("joplin", JoplinDir(options) + "/joplin_post.tif",
                 CrossDateSimulation(options.crossdate_frames, 4.0, 12),
                 options.SimDir() + "/joplin");
}

// A scene's frames, truth, meta and camera: the files Simulate() wrote in `dir`.
void UseSimulatedFlight(const std::string& dir, Scene* scene) {
  scene->frames = dir + "/frames";
  scene->truth = dir + "/truth.csv";
  scene->meta = dir + "/meta.csv";
  scene->camera = dir + "/camera.yaml";
}

// ---- sequential scenes (tracking, issue 14) ----------------------------------------------------

// The first xBD tiles with room for a dense flight; each a part of the sequential scenes.
constexpr int kSequentialTiles = 4;
// The blackout of the blackout scene: frames [20, 40) of each flight are recorded black.
constexpr int kBlackoutStart = 20;
constexpr int kBlackoutFrames = 20;

// A dense cross-date flight: 960 x 540 frames 0.5 s apart at 12 m/s (6 m), the altitude, turn
// rate and tilt changing as smoothly as a drone's do at 2 frames a second; optionally blacked
// out.
SimulationOptions SequentialSimulation(int frames, int seed, bool blackout,
                                       double drop_probability) {
  SimulationOptions simulation = CrossDateSimulation(frames, 0.5, seed);
  simulation.camera.width = 960;
  simulation.camera.height = 540;
  simulation.flight.altitude_step_m = 1;
  simulation.flight.turn_sigma_deg = 4;
  // A gimbal holds the camera within a degree of nadir; 5 degrees drawn afresh for every frame
  // would move the frame centre 11 m from one frame to the next at 125 m.
  simulation.flight.max_tilt_deg = 1;
  simulation.flight.drop_probability = drop_probability;
  if (blackout) {
    simulation.flight.blackout_start = kBlackoutStart;
    simulation.flight.blackout_frames = kBlackoutFrames;
  }
  return simulation;
}

std::string SequentialDir(const SuiteOptions& options, const std::string& scene,
                          const std::string& part) {
  return options.SimDir() + "/" + scene + (part.empty() ? "" : "/" + part);
}

// The tiles of the sequential scenes: the first kSequentialTiles whose cold-start flight
// simulated (their post image has room for a footprint).
std::vector<XbdTile> SequentialTiles(const SuiteOptions& options) {
  std::vector<XbdTile> tiles;
  for (const XbdTile& tile : XbdTiles(options)) {
    if (static_cast<int>(tiles.size()) == kSequentialTiles) break;
    if (fs::exists(XbdSimDir(options, tile) + "/truth.csv")) tiles.push_back(tile);
  }
  return tiles;
}

// The flight's meta.csv with a GNSS fix for its first frame (the last before the jamming), as
// meta-gnss.csv: the camera's position from truth.csv moved 1.5 m east and 1.5 m south, sigma
// 4 m (GNSS, and the frame centre up to 2.6 m from the point below a camera tilted 1 degree).
// The other frames get none.
constexpr double kGnssSigmaM = 4;
void WriteGnssMeta(const std::string& dir) {
  const CsvTable truth = CsvTable::Read(dir + "/truth.csv");
  GLVL_CHECK_IO(truth.rows() > 0, dir << "/truth.csv has no frames");
  const LatLon camera{truth.Number(0, truth.Column({"cam_lat"})),
                      truth.Number(0, truth.Column({"cam_lon"}))};
  const LatLon gnss = GeodesicDestination(camera, 135, 1.5 * std::sqrt(2.0));
  std::istringstream meta(ReadText(dir + "/meta.csv"));
  std::ostringstream out;
  std::string line;
  for (int row = 0; std::getline(meta, line); ++row) {
    if (row == 0) {
      out << line << ",prior_lat,prior_lon,prior_sigma_m\n";
    } else if (row == 1) {
      out << line << "," << GLVL_MESSAGE(std::setprecision(11) << gnss.lat) << ","
          << GLVL_MESSAGE(std::setprecision(11) << gnss.lon) << "," << kGnssSigmaM << "\n";
    } else {
      out << line << ",,,\n";
    }
  }
  WriteText(dir + "/meta-gnss.csv", out.str());
}

// xbd-seq and xbd-seq-blackout: the same flights (same seed), the second with its blackout; a
// tile whose post image has no room for the flight is skipped, as for the cold xBD scene.
void SimulateSequential(const SuiteOptions& options) {
  const std::vector<XbdTile> tiles = SequentialTiles(options);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const std::string part = tiles[i].name.substr(tiles[i].name.rfind('_') + 1);
    for (const bool blackout : {false, true}) {
      const std::string dir =
          SequentialDir(options, blackout ? "xbd-seq-blackout" : "xbd-seq", part);
      try {
        SimulateFlight("sequential " + part, tiles[i].post,
                       SequentialSimulation(options.sequential_frames, 200 + static_cast<int>(i),
                                            blackout, 0),
                       dir);
        WriteGnssMeta(dir);
      } catch (const std::exception& e) {
        std::cerr << "glvl-bench: sequential " << part << ": skipped: " << e.what() << "\n";
      }
    }
  }
  if (fs::exists(JoplinDir(options) + "/joplin_post.tif")) {
    SimulateFlight("joplin sequential", JoplinDir(options) + "/joplin_post.tif",
                   SequentialSimulation(2 * options.sequential_frames, 212, false, 0.1),
                   SequentialDir(options, "joplin-seq", ""));
    WriteGnssMeta(SequentialDir(options, "joplin-seq", ""));
  }
}

}  // namespace

std::vector<int> ScalingCopies(const SuiteOptions& options) {
  std::vector<int> copies = {1, 4, 16, 64};
  if (options.region) copies.push_back(kRegionCopies);
  return copies;
}

std::string SuiteOptions::SimDir() const { return work + (quick ? "/quick/sim" : "/sim"); }

std::string SuiteOptions::Signature() const {
  return GLVL_MESSAGE("frames " << frames << " exhaustive_frames " << exhaustive_frames
                                << " scaling_frames " << scaling_frames
                                << " scaling_exhaustive_frames " << scaling_exhaustive_frames
                                << " crossdate_tile_frames " << crossdate_tile_frames
                                << " crossdate_frames " << crossdate_frames << " quick " << quick);
}

const std::vector<int>& RecallK() {
  static const std::vector<int> k = {1, 5, 10, 20};
  return k;
}

// The sequential scenes (tracking, issue 14), when their flights were simulated.
void AddSequentialScenes(const SuiteOptions& options, std::vector<Scene>* scenes) {
  for (const bool blackout : {false, true}) {
    Scene scene;
    scene.name = blackout ? "xbd-seq-blackout" : "xbd-seq";
    scene.simulated = scene.cross_date = scene.sequential = true;
    scene.map_label = "xBD pre-fire tiles";
    if (blackout) {
      scene.blackout_start = kBlackoutStart;
      scene.blackout_end = kBlackoutStart + kBlackoutFrames;
    }
    for (const XbdTile& tile : SequentialTiles(options)) {
      Scene part;
      part.name = tile.name.substr(tile.name.rfind('_') + 1);
      const std::string dir = SequentialDir(options, scene.name, part.name);
      if (!fs::exists(dir + "/truth.csv")) continue;
      part.simulated = part.cross_date = part.sequential = true;
      part.map = tile.pre;
      part.map_label = "xBD " + part.name + " pre-fire";
      part.index_key = "xbd-" + part.name;  // the cold xBD scene's index
      UseSimulatedFlight(dir, &part);
      part.meta = dir + "/meta-gnss.csv";
      part.blackout_start = scene.blackout_start;
      part.blackout_end = scene.blackout_end;
      scene.parts.push_back(part);
    }
    if (scene.parts.empty()) continue;
    scene.description = GLVL_MESSAGE(
        "cross-date sequential flights (tracking): frames rendered from the post-fire xBD tiles, "
        "searched on the pre-fire ones; "
        << scene.parts.size() << " tiles, " << options.sequential_frames
        << " frames each, 960 x 540, 6 m apart (2 frames/s at 12 m/s), 100-150 m, a GNSS fix "
           "(sigma "
        << kGnssSigmaM << " m) for the first frame only"
        << (blackout ? GLVL_MESSAGE("; frames " << kBlackoutStart << "-"
                                                << kBlackoutStart + kBlackoutFrames - 1
                                                << " of each flight recorded black (a "
                                                << kBlackoutFrames << "-frame blackout)")
                     : std::string()));
    scenes->push_back(scene);
  }
  const std::string dir = SequentialDir(options, "joplin-seq", "");
  if (fs::exists(dir + "/truth.csv")) {
    Scene scene;
    scene.name = "joplin-seq";
    scene.simulated = scene.cross_date = scene.sequential = true;
    scene.targeted = false;
    scene.description = GLVL_MESSAGE(
        "cross-date stress case, sequential: the Joplin tornado pair, "
        << 2 * options.sequential_frames
        << " frames, 960 x 540, 6 m apart, 10% of them dropped (gaps of 12 m and more), a GNSS "
           "fix for the first frame only; "
           "reported, not targeted");
    scene.map = JoplinDir(options) + "/joplin_pre.tif";
    scene.map_label = "Joplin before the tornado";
    scene.index_key = "joplin";
    UseSimulatedFlight(dir, &scene);
    scene.meta = dir + "/meta-gnss.csv";
    scenes->push_back(scene);
  }
}

// brighton (real photos) and the simulated turku scenes, the same-source accuracy scenes.
void AddAccuracyScenes(const SuiteOptions& options, std::vector<Scene>* scenes) {
  const std::string brighton = options.root + "/data/brighton";
  Scene scene;
  scene.name = "brighton";
  scene.description =
      "18 real DJI frames (800 px), nadir, 40 m; orthophoto of the same flight (0.5 m/px)";
  scene.map = brighton + "/map/odm_orthophoto.tif";
  scene.map_label = "brighton orthophoto";
  scene.index_key = "brighton";
  scene.frames = brighton + "/frames";
  scene.truth = brighton + "/truth.csv";
  scene.truth_alt = brighton + "/truth_centre.csv";
  scene.camera = brighton + "/camera.yaml";
  // Not a map older than the flight: the orthophoto was made from these very photos, and
  // truth_centre.csv from the same reconstruction. Its frames' fixes are 2 map pixels off (the
  // relief the orthophoto's surface smooths, its 0.5 m pixels), not the default 4.
  scene.map_accuracy_m = 1.0;
  scenes->push_back(scene);

  const std::string sim = options.SimDir();
  scene = Scene();
  scene.simulated = true;
  scene.map_accuracy_m = 0;  // frames rendered from the map searched (and its copies)
  scene.name = "turku-native";
  scene.description =
      "realistic simulated flight over the test tiles 00-05, 100-150 m, tilt <= 5 deg, heading "
      "along track; the whole tile map at native resolution";
  scene.map = TurkuTiles(options);
  scene.map_label = "turku tiles";
  scene.index_key = "turku-tiles";
  scene.frames = sim + "/turku/frames";
  scene.truth = sim + "/turku/truth.csv";
  scene.meta = sim + "/turku/meta.csv";
  scene.camera = sim + "/turku/camera.yaml";
  scenes->push_back(scene);

  scene.name = "turku-1m";
  scene.description =
      "the same frames; the map degraded to 1 m/px (texture-sparse, like the paper's Village)";
  scene.map = DegradedMapPath(options);
  scene.map_label = "turku at 1 m/px";
  scene.index_key = "turku-1m";
  scenes->push_back(scene);

  scene.name = "turku-hard";
  scene.description =
      "hard simulated flight over tiles 00-05, 70-110 m: strong photometric change, season "
      "shift, many changed regions, tilt <= 15 deg, random heading, JPEG 75; native map";
  scene.map = TurkuTiles(options);
  scene.map_label = "turku tiles";
  scene.index_key = "turku-tiles";
  scene.frames = sim + "/turku-hard/frames";
  scene.truth = sim + "/turku-hard/truth.csv";
  scene.meta = sim + "/turku-hard/meta.csv";
  scene.camera = sim + "/turku-hard/camera.yaml";
  scenes->push_back(scene);
}

// The cross-date scenes of the shared data: the xBD tiles (one scene of many maps) and Joplin.
void AddCrossDateScenes(const SuiteOptions& options, std::vector<Scene>* scenes) {
  // xBD: each tile a map of its own (pre-fire), searched for frames rendered from its post-fire
  // image: a frame knows its area to about 460 m, as with a coarse position prior.
  Scene xbd;
  xbd.name = "xbd-santa-rosa";
  xbd.simulated = xbd.cross_date = true;
  xbd.map_label = "xBD pre-fire tiles";
  int tiles = 0;
  std::vector<std::string> skipped;
  for (const XbdTile& tile : XbdTiles(options)) {
    ++tiles;
    const std::string dir = XbdSimDir(options, tile);
    if (!fs::exists(dir + "/truth.csv") || fs::exists(dir + "/skipped.txt")) {
      skipped.push_back(tile.name.substr(tile.name.rfind('_') + 1));
      continue;
    }
    Scene part;
    part.name = tile.name.substr(tile.name.rfind('_') + 1);  // "00000012"
    part.simulated = part.cross_date = true;
    part.map = tile.pre;
    part.map_label = "xBD " + part.name + " pre-fire";
    part.index_key = "xbd-" + part.name;
    UseSimulatedFlight(dir, &part);
    xbd.parts.push_back(part);
  }
  if (!xbd.parts.empty()) {
    xbd.description = GLVL_MESSAGE(
        "cross-date: frames rendered from the post-fire (Oct 2017) satellite tiles of Santa "
        "Rosa, searched on the pre-fire ones (May/June 2017, partly another satellite and "
        "off-nadir angle), each tile its own 460 m map; "
        << options.crossdate_tile_frames << " frames per tile, 72 m apart, 100-150 m, "
        << xbd.parts.size() << " of " << tiles << " tiles"
        << (skipped.empty() ? std::string()
                            : " (no room for a footprint in the post image of " +
                                  Join(skipped) + ")")
        << "; pre/post co-registered to 1-4 m");
    scenes->push_back(xbd);
  }
  if (fs::exists(options.SimDir() + "/joplin/truth.csv")) {
    Scene scene;
    scene.name = "joplin";
    scene.simulated = scene.cross_date = true;
    scene.targeted = false;
    scene.description = GLVL_MESSAGE(
        "cross-date stress case: frames rendered from the aerial image of Joplin after the May "
        "2011 tornado, searched on the one before (debris, stripped trees, tarps); "
        << options.crossdate_frames << " frames, 48 m apart, 100-150 m; reported, not targeted");
    scene.map = JoplinDir(options) + "/joplin_pre.tif";
    scene.map_label = "Joplin before the tornado";
    scene.index_key = "joplin";
    const std::string dir = options.SimDir() + "/joplin";
    UseSimulatedFlight(dir, &scene);
    scenes->push_back(scene);
  }
}

// The scaling study: turku-1m's frames on mosaics of 1 to ScalingCopies() copies of its map.
void AddScalingScenes(const SuiteOptions& options, std::vector<Scene>* scenes) {
  for (int copies : ScalingCopies(options)) {
    Scene scene = FindScene(*scenes, "turku-1m");  // its frames
    scene.name = "scale-" + std::to_string(copies) + "x";
    scene.copies = copies;
    scene.map = MosaicPath(options, copies);
    const int n = static_cast<int>(std::lround(std::sqrt(copies)));
    scene.description = copies == 1 ? "the turku 1 m/px map"
                                    : GLVL_MESSAGE(n << " x " << n
                                                     << " mosaic of the 1 m/px map: the "
                                                        "original and mirrored, rolled, "
                                                        "graded copies");
    scene.map_label = GLVL_MESSAGE("turku 1 m/px, " << n << " x " << n << " copies");
    scene.index_key = copies == 1 ? "turku-1m" : "turku-1m-x" + std::to_string(copies);
    scenes->push_back(scene);
  }
}

std::vector<Scene> Scenes(const SuiteOptions& options) {
  std::vector<Scene> scenes;
  AddAccuracyScenes(options, &scenes);
  if (options.crossdate) {
    AddCrossDateScenes(options, &scenes);
    AddSequentialScenes(options, &scenes);
  }
  if (options.scaling) AddScalingScenes(options, &scenes);
  return scenes;
}

const Scene& FindScene(const std::vector<Scene>& scenes, const std::string& name) {
  for (const Scene& scene : scenes) {
    if (scene.name == name) return scene;
  }
  GLVL_THROW_ARG("unknown scene '" << name << "'");
}

void PrepareScenes(const SuiteOptions& options) {
  fs::create_directories(options.SimDir());
  fs::create_directories(options.work + "/index");
  fs::create_directories(options.work + "/maps");
  Simulate(options, "turku");
  Simulate(options, "turku-hard");
  if (options.crossdate) {
    SimulateXbd(options);
    SimulateJoplin(options);
    SimulateSequential(options);
  }
  WriteDegraded(options);
  if (options.scaling) {
    for (int copies : ScalingCopies(options)) {
      const int n = static_cast<int>(std::lround(std::sqrt(copies)));
      if (n > 1) WriteMosaic(options, n);
    }
  }
}

}  // namespace glvl::bench
