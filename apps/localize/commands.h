// The subcommands of glvl-localize; each adds itself to the CLI11 app and runs when chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "libglvl/georef/geo_map.h"
#include "libglvl/util/config.h"

namespace glvl::apps {

// Each registers its subcommand on `app` and returns the function that runs it.
std::function<int()> AddRunCommand(CLI::App* app);
std::function<int()> AddPresetsCommand(CLI::App* app);
std::function<int()> AddInfoCommand(CLI::App* app);
std::function<int()> AddIndexCommand(CLI::App* app);

// Says on stderr what building the index of `map` with `config` will do and, from a few feature
// cells read ahead (PatchIndex::Estimate), about how long it takes and what its features take on
// disk; `index_path` is named as where it is saved.
void AnnounceIndexBuild(const GeoMap& map, const Config& config, const std::string& index_path);

}  // namespace glvl::apps
