// Reading the scene file: `like` chains merged, every block read through its field list.
#include "bench/scene_file.h"

#include <algorithm>
#include <iterator>
#include <string>
#include <vector>

#include "libglvl/simulation/simulation_options.h"
#include "libglvl/util/check.h"
#include "libglvl/util/options.h"
#include "libglvl/util/strings.h"

namespace glvl::bench {

namespace {

// The suite's frame counts a flight may name (FlightRecipe::frames).
constexpr const char* kFrameCounts[] = {"frames", "crossdate_tile_frames", "crossdate_frames",
                                        "sequential_frames"};

}  // namespace

std::string Expand(const std::string& text, const Variables& variables, const std::string& where) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find("${", at);
    if (open == std::string::npos) break;
    const std::size_t close = text.find('}', open);
    GLVL_CHECK_ARG(close != std::string::npos, where << ": '${' without '}' in '" << text << "'");
    const std::string name = text.substr(open + 2, close - open - 2);
    const auto found = variables.find(name);
    if (found == variables.end()) {
      std::vector<std::string> known;
      for (const auto& [key, value] : variables) known.push_back(key);
      GLVL_THROW_ARG(where << ": unknown variable ${" << name << "} in '" << text
                           << "'; known: " << Join(known));
    }
    out += text.substr(at, open - at) + found->second;
    at = close + 1;
  }
  return out + text.substr(at);
}

void BindWrittenFields(Config& block, Scene* scene) {
  block.Read("description", &scene->description);
  block.Read("map", &scene->map);
  block.Read("map_label", &scene->map_label);
  block.Read("index_key", &scene->index_key);
  block.Read("frames", &scene->frames);
  block.Read("truth", &scene->truth);
  block.Read("truth_alt", &scene->truth_alt);
  block.Read("meta", &scene->meta);
  block.Read("camera", &scene->camera);
  block.Read("copies", &scene->copies);
  block.Read("cross_date", &scene->cross_date);
  block.Read("map_accuracy_m", &scene->map_accuracy_m);
  block.Read("targeted", &scene->targeted);
  block.Read("sequential", &scene->sequential);
  block.Read("methods", &scene->methods);
}

void Bind(Config& block, Scene* scene) {
  BindWrittenFields(block, scene);
  block.Read("simulated", &scene->simulated);
  block.Read("blackout_start", &scene->blackout_start);
  block.Read("blackout_end", &scene->blackout_end);
  if (block.Has("parts")) {
    Config parts = block.Block("parts");
    scene->parts.clear();
    for (const std::string& name : parts.Keys()) {
      Config part_block = parts.Block(name);
      Scene part;
      part.name = name;
      Bind(part_block, &part);
      scene->parts.push_back(part);
    }
  } else if (!scene->parts.empty()) {
    Config parts = block.Block("parts");
    for (Scene& part : scene->parts) {
      Config part_block = parts.Block(part.name);
      Bind(part_block, &part);
    }
  }
}

bool FirstFrameGnss::IsValid(std::string* error) const {
  GLVL_REQUIRE(sigma_m >= 0, "gnss_first_frame.sigma_m", sigma_m, ">= 0 (0: none)");
  return true;
}

void Bind(Config& block, FirstFrameGnss* gnss) {
  block.Read("sigma_m", &gnss->sigma_m);
  block.Read("east_m", &gnss->east_m);
  block.Read("south_m", &gnss->south_m);
}

bool FlightRecipe::IsValid(std::string* error) const {
  const std::vector<std::string> presets = SimulationPresetNames();
  GLVL_REQUIRE(std::find(presets.begin(), presets.end(), preset) != presets.end(),
               "flight.preset", "'" << preset << "'", "one of " << Join(presets));
  GLVL_REQUIRE(!dir.empty(), "flight.dir", "''", "a folder name");
  GLVL_REQUIRE(std::find(std::begin(kFrameCounts), std::end(kFrameCounts), frames) !=
                   std::end(kFrameCounts),
               "flight.frames", "'" << frames << "'", "one of " << Join(kFrameCounts));
  GLVL_REQUIRE(frames_factor >= 1, "flight.frames_factor", frames_factor, ">= 1");
  GLVL_REQUIRE(!(config.Has("flight") && config.Block("flight").Has("frames")),
               "flight.config.flight.frames", "set", "left out: flight.frames and frames_factor "
               "give the count, from the suite's options");
  return true;
}

void Bind(Config& block, FlightRecipe* flight) {
  block.Accept("recipe");  // resolved by ReadSceneFile
  block.Accept("like");
  block.Read("preset", &flight->preset);
  block.Read("frames", &flight->frames);
  block.Read("frames_factor", &flight->frames_factor);
  block.Read("dir", &flight->dir);
  block.Read("source", &flight->source);
  block.Read("area_tiles", &flight->area_tiles);
  BindBlock(block, "gnss_first_frame", &flight->gnss_first_frame);
  flight->config = block.Block("config");
}

bool TileSource::IsValid(std::string* error) const {
  GLVL_REQUIRE(dir.empty() != of.empty(), "tiles", "{dir: '" << dir << "', of: '" << of << "'}",
               "either a dir or an earlier scene (of)");
  GLVL_REQUIRE(first >= 0, "tiles.first", first, ">= 0 (0: all)");
  GLVL_REQUIRE(first == 0 || !of.empty(), "tiles.first", first, "0 with a dir (first: of `of`)");
  GLVL_REQUIRE(dir.empty() || !map_suffix.empty(), "tiles.map_suffix", "''",
               "the suffix of a tile's map file");
  return true;
}

void Bind(Config& block, TileSource* tiles) {
  block.Read("dir", &tiles->dir);
  block.Read("map_suffix", &tiles->map_suffix);
  block.Read("source_suffix", &tiles->source_suffix);
  block.Read("of", &tiles->of);
  block.Read("first", &tiles->first);
}

int FlightFrames(const FlightRecipe& flight, const SuiteOptions& options) {
  const int counts[] = {options.frames, options.crossdate_tile_frames, options.crossdate_frames,
                        options.sequential_frames};
  for (std::size_t i = 0; i < std::size(kFrameCounts); ++i) {
    if (flight.frames == kFrameCounts[i]) return counts[i] * flight.frames_factor;
  }
  GLVL_CHECK(false);  // FlightRecipe::IsValid() checked the name
  return 0;
}

namespace {

// An empty block at `path` of `source`, so that its messages name the scene it is read for.
Config EmptyBlockAt(const std::string& source, const std::vector<std::string>& path) {
  Config block = Config::Parse("{}", source);
  for (const std::string& key : path) block = block.Block(key);
  return block;
}

// The block `name` of `section` with the blocks it is `like` merged under it (the nearest last).
std::vector<Config> LikeChain(const Config& section, const std::string& name,
                              const std::string& what) {
  std::vector<Config> chain;
  std::vector<std::string> names;
  std::string current = name;
  while (true) {
    const std::string like_of = names.empty() ? "" : " (like of " + names.back() + ")";
    GLVL_CHECK_ARG(section.Has(current),
                   section.Where() << ": unknown " << what << " '" << current << "'" << like_of);
    GLVL_CHECK_ARG(std::find(names.begin(), names.end(), current) == names.end(),
                   section.Where() << ": '" << current << "' is like itself: "
                                   << Join(names, " -> ")
                                   << " -> " << current);
    names.push_back(current);
    const Config block = section.Block(current);
    chain.insert(chain.begin(), block);
    if (!block.Has("like")) return chain;
    current = Config(block).Require<std::string>("like");
  }
}

// The merged block: `chain` in order, over an empty block at `path`.
Config Merged(const std::string& source, const std::vector<std::string>& path,
              const std::vector<Config>& chain) {
  Config block = EmptyBlockAt(source, path);
  for (const Config& layer : chain) block.Merge(layer);
  return block;
}

// The map a scene writes before its rows run (map_from: {name: degrade | mosaic, from, ...}).
void ReadMapFrom(Config& block, SceneRecipe* recipe) {
  if (!block.Has("map_from")) return;
  Config map_from = block.Block("map_from");
  recipe->map_kind = map_from.Require<std::string>("name");
  recipe->map_source = map_from.Require<std::string>("from");
  if (recipe->map_kind == "degrade") {
    recipe->degradation = ReadOptions<MapDegradationOptions>(map_from);
  } else {
    GLVL_CHECK_ARG(recipe->map_kind == "mosaic", map_from.Where("name")
                                                     << " = '" << recipe->map_kind
                                                     << "', must be one of degrade, mosaic");
    map_from.CheckNoUnknownKeys();
  }
}

// The keys a scene may not combine: what its flight or tiles give it is not also written.
void CheckCombination(const Config& block, const SceneRecipe& recipe) {
  GLVL_CHECK_ARG(recipe.composite || !block.Has("part"),
                 block.Where("part") << ": only with tiles (a composite scene's parts)");
  if (recipe.simulated) {
    for (const char* key : {"frames", "truth", "meta", "camera"}) {
      GLVL_CHECK_ARG(!block.Has(key), block.Where(key) << ": not with a flight (the simulated "
                                                          "flight's files are the scene's)");
    }
  }
  if (!recipe.composite) return;
  GLVL_CHECK_ARG(recipe.simulated,
                 block.Where("tiles") << ": needs a flight (each part's frames are simulated)");
  const std::string& dir = recipe.flight.dir;
  GLVL_CHECK_ARG(dir.find("${tile}") != std::string::npos ||
                     dir.find("${part}") != std::string::npos,
                 block.Where("flight") << ".dir = '" << dir
                                       << "': must name ${tile} or ${part} (a folder per part)");
  for (const char* key : {"map", "map_from"}) {
    GLVL_CHECK_ARG(!block.Has(key),
                   block.Where(key) << ": not with tiles (each part's map is its tile)");
  }
}

// One scene's merged block into its recipe; `flights` is the file's recipes section.
SceneRecipe ReadScene(Config& block, const std::string& name, const Config& flights,
                      const std::string& source) {
  SceneRecipe recipe;
  recipe.scene.name = name;
  const Config written = block.Clone();  // as written: reading fills in the defaults
  for (const char* key : {"like", "flight", "tiles", "part", "map_from"}) block.Accept(key);
  BindWrittenFields(block, &recipe.scene);
  block.Read("needs", &recipe.needs);
  block.Read("optional", &recipe.optional);
  block.Read("skipped_note", &recipe.skipped_note);
  ReadMapFrom(block, &recipe);
  if (block.Has("flight")) {
    recipe.simulated = true;
    Config own = block.Block("flight");
    const std::string name_of_recipe = own.Require<std::string>("recipe");
    std::vector<Config> chain = LikeChain(flights, name_of_recipe, "flight recipe");
    chain.push_back(own);
    Config flight = Merged(source, {"scenes", name, "flight"}, chain);
    recipe.flight = ReadOptions<FlightRecipe>(flight);
  }
  if (block.Has("tiles")) {
    recipe.composite = true;
    Config tiles = block.Block("tiles");
    recipe.tiles = ReadOptions<TileSource>(tiles);
    Config part = block.Block("part");
    part.Read("map_label", &recipe.part.map_label);
    part.Read("index_key", &recipe.part.index_key);
    part.CheckNoUnknownKeys();
  }
  block.CheckNoUnknownKeys();
  CheckCombination(written, recipe);
  for (const std::string& need : recipe.needs) {
    GLVL_CHECK_ARG(need == "crossdate" || need == "scaling" || need == "region",
                   block.Where("needs") << " names '" << need
                                        << "', must be among crossdate, scaling, region");
  }
  for (const std::string& method : recipe.scene.methods) {
    RequireMethod(method, block.Where("methods"));
  }
  return recipe;
}

bool Needed(const SceneRecipe& recipe, const SuiteOptions& options) {
  for (const std::string& need : recipe.needs) {
    if ((need == "crossdate" && !options.crossdate) || (need == "scaling" && !options.scaling) ||
        (need == "region" && !options.region)) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::vector<SceneRecipe> ReadSceneFile(const SuiteOptions& options) {
  Config file = Config::Load(options.scenes);
  const Config flights = file.Block("flights");
  const Config scenes = file.Block("scenes");
  file.CheckNoUnknownKeys();
  std::vector<SceneRecipe> recipes;
  std::vector<std::string> composites;  // every composite scene so far, needed or not
  for (const std::string& name : scenes.Keys()) {
    Config block = Merged(options.scenes, {"scenes", name}, LikeChain(scenes, name, "scene"));
    SceneRecipe recipe = ReadScene(block, name, flights, options.scenes);
    const std::string& of = recipe.tiles.of;
    GLVL_CHECK_ARG(of.empty() || std::find(composites.begin(), composites.end(), of) !=
                                     composites.end(),
                   block.Where("tiles") << ".of: '" << of
                                        << "' is not an earlier scene with tiles");
    if (recipe.composite) composites.push_back(name);
    if (Needed(recipe, options)) recipes.push_back(recipe);
  }
  // A recipe no scene uses is checked too: its keys (its values are a scene's to complete).
  for (const std::string& name : Config(flights).Keys()) {
    Config block = Merged(options.scenes, {"flights", name},
                          LikeChain(flights, name, "flight recipe"));
    FlightRecipe flight;
    Bind(block, &flight);
    block.CheckNoUnknownKeys();
  }
  return recipes;
}

}  // namespace glvl::bench
