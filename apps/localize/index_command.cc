// glvl-localize index: build a map's patch index ahead of a run, whole or in shards on several
// machines (PatchIndex::BuildShard, Merge), and say what a build will take.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "apps/common/map_args.h"
#include "apps/localize/commands.h"
#include "libglvl/georef/tiling.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/util/check.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/strings.h"
#include "plugins/builtin_plugins.h"

namespace glvl::apps {

void AnnounceIndexBuild(const GeoMap& map, const Config& config, const std::string& index_path) {
  Config copy = config.Clone();
  const IndexOptions index = LocalizerOptions::FromConfig(copy).index;
  Config detector_block = copy.Block("detector");
  const std::unique_ptr<Detector> detector = DetectorRegistry().Create(detector_block);
  const std::vector<IndexOptions> levels = index.Levels(map);
  IndexEstimate total;
  bool reduced = false;
  for (const IndexOptions& level : levels) {
    // About 1% of the patches, at most 8 cells: 4% or less of a build by cells (a quarter as
    // many cells as patches), 1% of one by patches.
    const std::size_t patches = TileMap(map, level.tiling).size();
    const int samples = static_cast<int>(std::clamp<std::size_t>(patches / 100, 1, 8));
    Config retriever_block = copy.Block("retriever").Clone();
    const std::unique_ptr<GlobalDescriptor> retriever =
        GlobalDescriptorRegistry().Create(retriever_block);  // trained on the sample alone
    const IndexEstimate estimate =
        PatchIndex::Estimate(map, level, *detector, samples, retriever.get());
    total.patches += estimate.patches;
    total.cells += estimate.cells;
    total.with_data += estimate.with_data;
    total.sampled += estimate.sampled;
    total.seconds += estimate.seconds + estimate.describe_seconds;
    total.bytes += estimate.bytes;
    // As the build decides (LearnReduction), taking every patch for one with data.
    reduced = reduced || (level.descriptor_dims > 0 &&
                          estimate.patches >= static_cast<std::size_t>(level.reduction_samples));
  }
  const double km2 = map.width() * map.height() * std::pow(map.meters_per_pixel(), 2) / 1e6;
  std::cerr << "glvl-localize: building the patch index: " << total.patches
            << (total.patches == 1 ? " patch" : " patches") << " of " << index.tiling.size << " "
            << index.tiling.UnitName() << (levels.size() > 1 ? " in 2 levels" : "") << " over "
            << std::round(km2 * 100) / 100 << " km2 (" << map.width() << " x " << map.height()
            << " px at " << std::round(map.meters_per_pixel() * 1000) / 1000 << " m/px)";
  std::cerr << ", features detected in " << total.cells << (total.cells == 1 ? " cell" : " cells");
  if (total.with_data < total.cells) std::cerr << " (" << total.with_data << " with data)";
  std::cerr << " and the patches described; about " << HumanSeconds(total.seconds)
            << (reduced ? ", then the global descriptors' reduction learned from " +
                              std::to_string(index.reduction_samples) + " patches,"
                        : "")
            << " and " << HumanBytes(total.bytes) << " of features on disk (from "
            << total.sampled << (total.sampled == 1 ? " cell" : " cells") << " read ahead)"
            << (index_path.empty() ? "" : "; saved to " + index_path) << "\n";
}

namespace {

struct IndexArgs {
  MapArgs map;
  std::string config, preset, index, shard;
  int merge = 0;
  bool keep_shards = false;
  int threads = 0;
};

// "I/N" as shard I of N.
std::pair<int, int> ParseShard(const std::string& text) {
  int shard = -1, count = 0;
  char slash = 0;
  std::istringstream in(text);
  in >> shard >> slash >> count;
  GLVL_CHECK_ARG(in && in.peek() == EOF && slash == '/' && count >= 1 && shard >= 0 &&
                     shard < count,
                 "--shard '" << text << "': expected I/N with 0 <= I < N (shard 0 of 4: 0/4)");
  return {shard, count};
}

// The file of shard `shard` of `count` of the index level saved at `path`.
std::string ShardPath(const std::string& path, int shard, int count) {
  return path + ".shard-" + std::to_string(shard) + "-of-" + std::to_string(count);
}

int Index(const IndexArgs& args) {
  if (args.threads > 0) cv::setNumThreads(args.threads);
  RegisterBuiltinPlugins();
  const GeoMap map = args.map.Open();
  const Config user = args.config.empty() ? Config() : Config::Load(args.config);
  Config config = ResolveConfig(user, args.preset);
  const bool interactive = ProgressBar::IsTerminal(2);
  if (args.shard.empty() && args.merge == 0) {  // the whole index, as a run would build it
    ProgressBar bar(std::cerr, "index ", interactive);
    bool announced = false;
    const Localizer localizer(map, config, args.index, [&](std::size_t done, std::size_t total) {
      if (!announced) AnnounceIndexBuild(map, config, args.index);
      announced = true;
      bar.Update(done, total);
    });
    bar.Finish();
    std::cerr << "glvl-localize: index " << (localizer.index_loaded() ? "up to date" : "built")
              << " in " << args.index << "\n";
    return 0;
  }
  Config resolved = config.Clone();
  const LocalizerComponents components = LocalizerComponents::FromConfig(resolved);
  const std::vector<IndexLevelFile> files =
      IndexLevelFiles(map, resolved, components.options.index, *components.detector,
                      *components.retriever, args.index);
  for (const IndexLevelFile& file : files) {
    ProgressBar level_bar(std::cerr, "index ", interactive);  // one per level
    const auto level_update = [&](std::size_t done, std::size_t total) {
      level_bar.Update(done, total);
    };
    if (!args.shard.empty()) {
      const auto [shard, count] = ParseShard(args.shard);
      const std::string path = ShardPath(file.path, shard, count);
      PatchIndex::BuildShard(map, file.options, *components.detector, file.signature, shard,
                             count, path, level_update);
      level_bar.Finish();
      std::cerr << "glvl-localize: shard " << shard << " of " << count << " written to " << path
                << "\n";
    } else {
      std::vector<std::string> shards, missing;
      for (int shard = 0; shard < args.merge; ++shard) {
        shards.push_back(ShardPath(file.path, shard, args.merge));
        if (!std::filesystem::exists(shards.back())) missing.push_back(std::to_string(shard));
      }
      GLVL_CHECK_IO(missing.empty(), "--merge " << args.merge << ": shard " << Join(missing)
                                                << " of " << args.merge << " not built (no "
                                                << ShardPath(file.path, std::stoi(missing[0]),
                                                             args.merge)
                                                << "); build it with --shard " << missing[0]
                                                << "/" << args.merge);
      Config block = resolved.Block("retriever");
      const std::unique_ptr<GlobalDescriptor> retriever = GlobalDescriptorRegistry().Create(block);
      const PatchIndex index =
          PatchIndex::Merge(map, file.options, *components.detector, retriever.get(),
                            file.signature, shards, level_update);
      level_bar.Finish();
      index.Save(file.path, *retriever);
      if (!args.keep_shards) {
        for (const std::string& shard : shards) std::filesystem::remove(shard);
      }
      std::cerr << "glvl-localize: " << args.merge << " shards merged into " << file.path
                << (args.keep_shards ? "" : " (shard files removed)") << "\n";
    }
  }
  return 0;
}

}  // namespace

std::function<int()> AddIndexCommand(CLI::App* app) {
  auto args = std::make_shared<IndexArgs>();
  CLI::App* index = app->add_subcommand(
      "index", "Build a map's patch index ahead of runs, whole or in shards on several machines");
  args->map.AddTo(index);
  auto* config = index->add_option("--config", args->config,
                                   "Config YAML/JSON, as for run (its index, detector and "
                                   "retriever blocks decide the index)");
  index->add_option("--preset", args->preset, "Named configuration, as for run")
      ->excludes(config);
  index->add_option("--index", args->index, "The index file, as run's --index")->required();
  auto* shard = index->add_option("--shard", args->shard,
                                  "I/N: build shard I (0-based) of N alone, into "
                                  "INDEX.shard-I-of-N: its share of the map's feature cells");
  index->add_option("--merge", args->merge,
                    "N: merge INDEX.shard-0-of-N ... INDEX.shard-(N-1)-of-N into INDEX, once "
                    "every shard is built: the index a whole build gives; the shard files are "
                    "then removed (--keep-shards keeps them)")
      ->check(CLI::PositiveNumber)
      ->excludes(shard);
  index->add_flag("--keep-shards", args->keep_shards,
                  "With --merge: keep the shard files (by default removed once the index is "
                  "saved)");
  index->add_option("--threads", args->threads,
                    "Threads for OpenCV's parallel loops; default: every core")
      ->check(CLI::NonNegativeNumber);
  index->footer(
      "A run given the same map, config and --index then loads the index instead of building\n"
      "it. Shards share only the map and the folder they are written to: on a cluster, every\n"
      "machine must see both (apps/cluster/build_index.py runs the shards on a Dask cluster).\n"
      "With a fine level (index.fine_upsample), each level is built, sharded and merged alike.\n"
      "Examples:\n"
      "  glvl-localize index --map region.tif --preset sift --index region.idx\n"
      "  glvl-localize index --map region.tif --preset sift --index region.idx --shard 0/2\n"
      "  glvl-localize index --map region.tif --preset sift --index region.idx --shard 1/2\n"
      "  glvl-localize index --map region.tif --preset sift --index region.idx --merge 2\n");
  return [args]() { return Index(*args); };
}

}  // namespace glvl::apps
