// The benchmark's scenes: the recipes of the scene file (scene_file.cc) made into scenes, their
// flights simulated and their maps written (scene_maps.cc) when PrepareScenes() runs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <opencv2/core.hpp>
#include <sstream>
#include <utility>

#include "bench/bench.h"
#include "bench/scene_file.h"
#include "bench/scene_maps.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/simulation/simulation_options.h"
#include "libglvl/simulation/simulator.h"
#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"

namespace glvl::bench {

namespace {

namespace fs = std::filesystem;

// The bounding box of the tiles `names` of the tile CSV `csv`, [min_lat, min_lon, max_lat,
// max_lon]: a flight's area.
std::vector<double> TilesBox(const std::string& csv, const std::vector<std::string>& names) {
  const CsvTable table = CsvTable::Read(csv);
  const int name = table.Column({"filename"});
  const int top = table.Column({"top_left_lat"});
  const int left = table.Column({"top_left_lon"});
  const int bottom = table.Column({"bottom_right_lat"});
  const int right = table.Column({"bottom_right_long", "bottom_right_lon"});
  std::vector<double> box = {90, 180, -90, -180};
  std::size_t found = 0;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    if (std::find(names.begin(), names.end(), table.Text(row, name)) == names.end()) continue;
    ++found;
    box[0] = std::min(box[0], table.Number(row, bottom));
    box[1] = std::min(box[1], table.Number(row, left));
    box[2] = std::max(box[2], table.Number(row, top));
    box[3] = std::max(box[3], table.Number(row, right));
  }
  GLVL_CHECK_ARG(found == names.size(),
                 csv << ": expected tiles " << Join(names) << ", found " << found << " of them");
  return box;
}

// The simulation of `flight` over `source`: its preset, its config, the suite's frame count;
// part `index` of a composite scene gets the seed + index.
// Without `with_area` the area tiles are not read (listing the scenes needs no data).
SimulationOptions FlightSimulation(const FlightRecipe& flight, const std::string& source,
                                   int index, const SuiteOptions& options, bool with_area) {
  Config config = SimulationPreset(flight.preset);
  config.Merge(flight.config);
  Config flight_block = config.Block("flight");
  flight_block.Set("frames", FlightFrames(flight, options));
  if (with_area && !flight.area_tiles.empty()) {
    flight_block.Set("area", TilesBox(source, flight.area_tiles));
  }
  SimulationOptions simulation = SimulationOptions::FromConfig(config);
  simulation.seed += index;
  return simulation;
}

// What a simulated flight folder's marker holds: the flight's source and options.
std::string FlightSignature(const std::string& source, const SimulationOptions& simulation) {
  return "map: " + source + "\n" + simulation.ToConfig().ToYaml();
}

// Renders `simulation` over `source` into `dir` unless the frames there were made with the same
// options.
void SimulateFlight(const std::string& label, const std::string& source,
                    const SimulationOptions& simulation, const std::string& dir) {
  const std::string signature = FlightSignature(source, simulation);
  const std::string marker = dir + "/bench-simulation.yaml";
  if (fs::exists(marker) && ReadText(marker) == signature) {
    std::cerr << "glvl-bench: " << label << ": simulated frames in " << dir << " are current\n";
    return;
  }
  const GeoMap map = GeoMap::Open(source);
  ProgressBar bar(std::cerr, "simulate " + label, ProgressBar::IsTerminal(2));
  const SimulationReport report = glvl::Simulate(
      map, simulation, dir, [&](std::size_t done, std::size_t total) { bar.Update(done, total); });
  bar.Finish();
  std::cerr << "glvl-bench: simulated " << dir << ": " << report.BriefReport() << "\n";
  WriteText(marker, signature);
}

// A composite scene's part: simulated as above, or, when its source has no room for the flight
// (a tile's holes), left out with the reason in its folder's skipped.txt (not tried again while
// the options stay the same).
void SimulatePart(const std::string& label, const std::string& source,
                  const SimulationOptions& simulation, const std::string& dir) {
  const std::string skipped = dir + "/skipped.txt";
  const std::string signature = FlightSignature(source, simulation);
  if (fs::exists(skipped) && ReadText(skipped).rfind(signature, 0) == 0) return;
  try {
    SimulateFlight(label, source, simulation, dir);
    fs::remove(skipped);
  } catch (const std::exception& e) {
    fs::create_directories(dir);
    WriteText(skipped, signature + "# " + e.what() + "\n");
    std::cerr << "glvl-bench: " << label << ": skipped: " << e.what() << "\n";
  }
}

// The flight's meta.csv with a GNSS fix for its first frame (the last before the jamming), as
// meta-gnss.csv: the camera's position from truth.csv moved by `gnss`. The other frames get none.
void WriteGnssMeta(const std::string& dir, const FirstFrameGnss& gnss) {
  const CsvTable truth = CsvTable::Read(dir + "/truth.csv");
  GLVL_CHECK_IO(truth.rows() > 0, dir << "/truth.csv has no frames");
  const LatLon camera{truth.Number(0, truth.Column({"cam_lat"})),
                      truth.Number(0, truth.Column({"cam_lon"}))};
  const double bearing_deg = std::atan2(gnss.east_m, -gnss.south_m) * 180 / CV_PI;
  const LatLon fix =
      GeodesicDestination(camera, bearing_deg, std::hypot(gnss.east_m, gnss.south_m));
  std::istringstream meta(ReadText(dir + "/meta.csv"));
  std::ostringstream out;
  std::string line;
  for (int row = 0; std::getline(meta, line); ++row) {
    if (row == 0) {
      out << line << ",prior_lat,prior_lon,prior_sigma_m\n";
    } else if (row == 1) {
      out << line << "," << GLVL_MESSAGE(std::setprecision(11) << fix.lat) << ","
          << GLVL_MESSAGE(std::setprecision(11) << fix.lon) << "," << gnss.sigma_m << "\n";
    } else {
      out << line << ",,,\n";
    }
  }
  WriteText(dir + "/meta-gnss.csv", out.str());
}

// A tile of a composite scene: its map and the image its frames are rendered from.
struct Tile {
  std::string name;  // "santa-rosa-wildfire_00000012"
  std::string map, source;
  std::string Part() const { return name.substr(name.rfind('_') + 1); }  // "00000012"
};

// Every <dir>/<tile><map_suffix> with its <tile><source_suffix> beside it, by name.
std::vector<Tile> TilesInFolder(const TileSource& source, const Variables& variables,
                                const std::string& where) {
  const std::string dir = Expand(source.dir, variables, where);
  std::vector<Tile> tiles;
  if (!fs::is_directory(dir)) return tiles;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string file = entry.path().filename().string();
    const std::string& suffix = source.map_suffix;
    if (file.size() <= suffix.size() ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    Tile tile;
    tile.name = file.substr(0, file.size() - suffix.size());
    tile.map = entry.path().string();
    tile.source = dir + "/" + tile.name + source.source_suffix;
    if (fs::exists(tile.source)) tiles.push_back(tile);
  }
  std::sort(tiles.begin(), tiles.end(),
            [](const Tile& a, const Tile& b) { return a.name < b.name; });
  return tiles;
}

// Makes the scene file's recipes into scenes, in order; with `prepare`, first writes each one's
// map and simulates its flights.
class SceneBuilder {
 public:
  SceneBuilder(const SuiteOptions& options, bool prepare) : options_(options), prepare_(prepare) {
    base_ = {{"root", options.root},
             {"data", options.data},
             {"work", options.work},
             {"sim", options.SimDir()}};
  }

  // The scene, or none when it cannot run (an optional one without its data, a composite one
  // without a simulated part).
  std::optional<Scene> Build(const SceneRecipe& recipe) {
    Variables variables = base_;
    if (recipe.simulated) {
      variables["flight_frames"] = std::to_string(FlightFrames(recipe.flight, options_));
    }
    const std::string where = options_.scenes + ": scenes." + recipe.scene.name;
    std::optional<Scene> scene = recipe.composite ? Composite(recipe, variables, where)
                                                  : Single(recipe, variables, where);
    if (scene && recipe.composite) tiles_of_[recipe.scene.name] = kept_tiles_;
    return scene;
  }

 private:
  // The text fields of `scene` expanded; a message names the field ("WHERE.map: ...").
  static void ExpandText(const Variables& variables, const std::string& where, Scene* scene) {
    const std::pair<const char*, std::string*> fields[] = {
        {"description", &scene->description}, {"map", &scene->map},
        {"map_label", &scene->map_label},     {"index_key", &scene->index_key},
        {"frames", &scene->frames},           {"truth", &scene->truth},
        {"truth_alt", &scene->truth_alt},     {"meta", &scene->meta},
        {"camera", &scene->camera}};
    for (const auto& [field, text] : fields) {
      *text = Expand(*text, variables, where + "." + field);
    }
  }

  // Points `scene` at the simulated flight in `dir`; with prepare_, simulates it first.
  void UseFlight(const SceneRecipe& recipe, const std::string& source, int index,
                 const std::string& dir, const std::string& label, Scene* scene) const {
    // An optional scene whose source is missing is not simulated (nor its area read).
    const bool simulate = prepare_ && (!recipe.optional || fs::exists(source));
    const SimulationOptions simulation =
        FlightSimulation(recipe.flight, source, index, options_, simulate);
    const bool gnss = recipe.flight.gnss_first_frame.sigma_m > 0;
    if (simulate) {
      recipe.composite ? SimulatePart(label, source, simulation, dir)
                       : SimulateFlight(label, source, simulation, dir);
      if (gnss && fs::exists(dir + "/truth.csv")) {
        WriteGnssMeta(dir, recipe.flight.gnss_first_frame);
      }
    }
    scene->simulated = true;
    scene->frames = dir + "/frames";
    scene->truth = dir + "/truth.csv";
    scene->meta = dir + (gnss ? "/meta-gnss.csv" : "/meta.csv");
    scene->camera = dir + "/camera.yaml";
    if (simulation.flight.blackout_start >= 0 && simulation.flight.blackout_frames > 0) {
      scene->blackout_start = simulation.flight.blackout_start;
      scene->blackout_end = simulation.flight.blackout_start + simulation.flight.blackout_frames;
    }
  }

  // Writes the map of `recipe` (degraded or a mosaic) when prepare_ and it is not current.
  void WriteMap(const SceneRecipe& recipe, const Scene& scene, const Variables& variables,
                const std::string& where) const {
    if (!prepare_ || recipe.map_kind.empty()) return;
    const std::string source = Expand(recipe.map_source, variables, where + ".map_from.from");
    if (recipe.map_kind == "degrade") {
      WriteDegraded(source, recipe.degradation, scene.map);
    } else {
      WriteMosaic(source, scene.copies, scene.map);
    }
  }

  std::optional<Scene> Single(const SceneRecipe& recipe, const Variables& variables,
                              const std::string& where) {
    Scene scene = recipe.scene;
    ExpandText(variables, where, &scene);
    kept_tiles_.clear();
    WriteMap(recipe, scene, variables, where);
    if (recipe.simulated) {
      const std::string dir =
          options_.SimDir() + "/" + Expand(recipe.flight.dir, variables, where + ".flight.dir");
      const std::string source =
          Expand(recipe.flight.source, variables, where + ".flight.source");
      UseFlight(recipe, source, 0, dir, scene.name, &scene);
    }
    if (recipe.optional && !(fs::exists(scene.map) && fs::exists(scene.truth))) return {};
    return scene;
  }

  std::optional<Scene> Composite(const SceneRecipe& recipe, Variables variables,
                                 const std::string& where) {
    std::vector<Tile> tiles;
    if (recipe.tiles.of.empty()) {
      tiles = TilesInFolder(recipe.tiles, variables, where + ".tiles.dir");
      GLVL_CHECK_ARG(!tiles.empty() || recipe.optional,
                     where << ".tiles: no <tile>" << recipe.tiles.map_suffix << " with its <tile>"
                           << recipe.tiles.source_suffix << " in '"
                           << Expand(recipe.tiles.dir, variables, where + ".tiles.dir") << "'");
    } else {
      const auto found = tiles_of_.find(recipe.tiles.of);
      GLVL_CHECK_ARG(found != tiles_of_.end() || recipe.optional,
                     where << ".tiles.of: '" << recipe.tiles.of
                           << "' was left out (its data is missing, or the suite runs it not)");
      if (found != tiles_of_.end()) tiles = found->second;
      if (recipe.tiles.first > 0 && static_cast<int>(tiles.size()) > recipe.tiles.first) {
        tiles.resize(recipe.tiles.first);
      }
    }
    Scene scene = recipe.scene;
    kept_tiles_.clear();
    std::vector<std::string> skipped;
    for (std::size_t i = 0; i < tiles.size(); ++i) {
      Variables part_variables = variables;
      part_variables["tile"] = tiles[i].name;
      part_variables["part"] = tiles[i].Part();
      Scene part = recipe.part;
      part.name = tiles[i].Part();
      part.cross_date = recipe.scene.cross_date;
      part.sequential = recipe.scene.sequential;
      ExpandText(part_variables, where + ".part", &part);
      part.map = tiles[i].map;
      const std::string dir =
          options_.SimDir() + "/" +
          Expand(recipe.flight.dir, part_variables, where + ".flight.dir");
      UseFlight(recipe, tiles[i].source, static_cast<int>(i), dir,
                scene.name + " " + part.name, &part);
      if (!fs::exists(part.truth) || fs::exists(dir + "/skipped.txt")) {
        skipped.push_back(part.name);
        continue;
      }
      scene.parts.push_back(part);
      kept_tiles_.push_back(tiles[i]);
    }
    if (scene.parts.empty()) return {};
    variables["parts"] = std::to_string(scene.parts.size());
    variables["tiles"] = std::to_string(tiles.size());
    variables["skipped_tiles"] = Join(skipped);
    variables["skipped"] =
        skipped.empty() ? "" : Expand(recipe.skipped_note, variables, where + ".skipped_note");
    ExpandText(variables, where, &scene);
    scene.simulated = recipe.simulated;
    scene.blackout_start = scene.parts[0].blackout_start;  // the same flights, the same blackout
    scene.blackout_end = scene.parts[0].blackout_end;
    return scene;
  }

  const SuiteOptions& options_;
  const bool prepare_;
  Variables base_;
  std::map<std::string, std::vector<Tile>> tiles_of_;  // each composite scene's kept tiles
  std::vector<Tile> kept_tiles_;                       // the last scene's
};

std::vector<Scene> BuildScenes(const SuiteOptions& options, bool prepare) {
  std::vector<Scene> scenes;
  SceneBuilder builder(options, prepare);
  for (const SceneRecipe& recipe : ReadSceneFile(options)) {
    if (std::optional<Scene> scene = builder.Build(recipe)) scenes.push_back(*scene);
  }
  return scenes;
}

}  // namespace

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

std::vector<Scene> Scenes(const SuiteOptions& options) { return BuildScenes(options, false); }

void PrepareScenes(const SuiteOptions& options) {
  fs::create_directories(options.SimDir());
  fs::create_directories(options.work + "/index");
  fs::create_directories(options.work + "/maps");
  BuildScenes(options, true);
}

const Scene& FindScene(const std::vector<Scene>& scenes, const std::string& name) {
  for (const Scene& scene : scenes) {
    if (scene.name == name) return scene;
  }
  GLVL_THROW_ARG("unknown scene '" << name << "'");
}

}  // namespace glvl::bench
