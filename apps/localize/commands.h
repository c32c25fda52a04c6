// The subcommands of glvl-localize; each adds itself to the CLI11 app and runs when chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace glvl::apps {

// Registers `info` on `app`; returns the function that runs it.
std::function<int()> AddInfoCommand(CLI::App* app);

}  // namespace glvl::apps
