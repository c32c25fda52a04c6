// The subcommands of glvl-localize; each adds itself to the CLI11 app and runs when chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace glvl::apps {

// Each registers its subcommand on `app` and returns the function that runs it.
std::function<int()> AddRunCommand(CLI::App* app);
std::function<int()> AddPresetsCommand(CLI::App* app);
std::function<int()> AddInfoCommand(CLI::App* app);

}  // namespace glvl::apps
