// The scene file (bench/scenes.yaml, or --scenes FILE) as written: each scene and flight recipe
// with what it is `like` merged under it, its keys checked, its text not yet expanded. Turning a
// recipe into a Scene (its parts, its simulated files) is scenes.cc's.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "libglvl/simulation/simulation_options.h"
#include "libglvl/util/config.h"

namespace glvl::bench {

// The fields of a Scene that a scene file sets (Bind(Config&, Scene*) adds those derived from its
// flight and tiles: simulated, the blackout, parts).
void BindWrittenFields(Config& block, Scene* scene);

// The values of ${name} in a scene's text.
using Variables = std::map<std::string, std::string>;

// `text` with every ${name} replaced by its value. An unknown name throws, naming `where`:
//   "bench/scenes.yaml: scenes.joplin.map: unknown variable ${date} in '${date}/x.tif'; known:
//   data, root, sim, work".
std::string Expand(const std::string& text, const Variables& variables, const std::string& where);

// A GNSS fix written for the first frame of a flight (meta-gnss.csv): the camera's true position
// moved east and south, with its sigma. sigma_m 0: none.
struct FirstFrameGnss {
  double sigma_m = 0;
  double east_m = 0, south_m = 0;
  bool IsValid(std::string* error) const;
};
void Bind(Config& block, FirstFrameGnss* gnss);

// A simulated flight: a recipe of the file's `flights` section with the scene's `flight` keys
// merged over it.
struct FlightRecipe {
  std::string preset = "realistic";  // SimulationPreset()
  // Which of the suite's frame counts the flight gets (SuiteOptions: frames,
  // crossdate_tile_frames, crossdate_frames, sequential_frames), times frames_factor.
  std::string frames = "frames";
  int frames_factor = 1;
  std::string dir;     // under SuiteOptions::SimDir(); may name ${tile} and ${part}
  std::string source;  // the image the frames are rendered from (a composite scene: its tiles')
  // flight.area: the bounding box of these tiles of `source` (a tile CSV); none: all of it.
  std::vector<std::string> area_tiles;
  FirstFrameGnss gnss_first_frame;
  Config config;  // merged over the preset: seed, flight, camera, meta, ...

  bool IsValid(std::string* error) const;
};
void Bind(Config& block, FlightRecipe* flight);

// Where a composite scene's tiles come from: the files of a folder, or an earlier scene's parts.
struct TileSource {
  // Every <dir>/<tile><map_suffix> with a <dir>/<tile><source_suffix> beside it, by name.
  std::string dir, map_suffix, source_suffix;
  // Or the simulated parts of the scene `of`, the first `first` of them (0: all).
  std::string of;
  int first = 0;

  bool IsValid(std::string* error) const;
};
void Bind(Config& block, TileSource* tiles);

// One scene of the file.
struct SceneRecipe {
  Scene scene;  // the fields the file sets (Bind(Config&, Scene*)'s written ones), unexpanded
  std::vector<std::string> needs;  // "crossdate", "scaling", "region": the suite runs it with
  bool optional = false;           // left out when its data is missing (scenes.yaml)
  std::string skipped_note;        // ${skipped} when tiles were left out
  bool simulated = false;          // has a flight
  FlightRecipe flight;
  bool composite = false;  // has tiles
  TileSource tiles;
  Scene part;  // a composite scene's keys for each part (map_label, index_key), unexpanded
  // The map is written (scene_maps.cc): "degrade" (from `map_source` by `degradation`),
  // "mosaic" (of `map_source`, scene.copies copies) or not at all ("").
  std::string map_kind;
  std::string map_source;
  MapDegradationOptions degradation;
};

// The scenes of options.scenes whose needs the suite meets, in file order. An unknown key,
// recipe, scene or method, or a `like` cycle, throws naming the file and the key.
std::vector<SceneRecipe> ReadSceneFile(const SuiteOptions& options);

// The frames a flight gets: the suite's count it names, times its factor.
int FlightFrames(const FlightRecipe& flight, const SuiteOptions& options);

}  // namespace glvl::bench
