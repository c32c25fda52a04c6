// glvl-localize presets: the named configurations, one line each.
#include <cstdio>

#include "apps/localize/commands.h"
#include "libglvl/localization/presets.h"

namespace glvl::apps {

std::function<int()> AddPresetsCommand(CLI::App* app) {
  auto show = std::make_shared<std::string>();
  CLI::App* presets = app->add_subcommand("presets", "List the named configurations");
  presets->add_option("--show", *show, "Print the full YAML of one preset");
  presets->footer(
      "Examples:\n"
      "  glvl-localize presets\n"
      "  glvl-localize presets --show orb > my.yaml   # a starting point for --config\n");
  return [show]() {
    if (!show->empty()) {
      std::printf("%s", Preset(*show).ToYaml().c_str());
      return 0;
    }
    const std::string fallback = DefaultPresetName();
    for (const PresetInfo& preset : Presets()) {
      std::printf("%-18s %s%s\n", preset.name.c_str(), preset.description.c_str(),
                  preset.name == fallback ? " [default]" : "");
    }
    return 0;
  };
}

}  // namespace glvl::apps
