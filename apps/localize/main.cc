// glvl-localize: localize drone frames on a geo-referenced map, and inspect maps.
#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>

#include "apps/common/allocator.h"
#include "apps/localize/commands.h"

int main(int argc, char** argv) {
  glvl::apps::TuneToolAllocator();
  CLI::App app("glvl-localize: visual localization of drone frames on a geo-referenced map",
               "glvl-localize");
  app.require_subcommand(1);
  app.footer(
      "Run 'glvl-localize COMMAND --help' for a command's options.\n"
      "Examples:\n"
      "  glvl-localize run --map data/brighton/map/odm_orthophoto.tif --frames "
      "data/brighton/frames \\\n"
      "      --truth data/brighton/truth.csv --output out/brighton\n"
      "  glvl-localize presets\n"
      "  glvl-localize info --map data/brighton/map/odm_orthophoto.tif\n"
      "  glvl-localize index --map region.tif --preset sift --index region.idx --shard 0/4\n");
  struct Command {
    CLI::App* app;
    std::function<int()> run;
  };
  std::vector<Command> commands;
  const auto add = [&](std::function<int()> run) {
    commands.push_back({app.get_subcommands({}).back(), std::move(run)});
  };
  add(glvl::apps::AddRunCommand(&app));
  add(glvl::apps::AddPresetsCommand(&app));
  add(glvl::apps::AddInfoCommand(&app));
  add(glvl::apps::AddIndexCommand(&app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const Command& command : commands) {
      if (command.app->parsed()) return command.run();
    }
  } catch (const std::exception& e) {
    std::cerr << "glvl-localize: error: " << e.what() << "\n";
    return 2;
  }
  return 1;
}
