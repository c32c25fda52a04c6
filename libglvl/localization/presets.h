// Named configurations, as hloc's `confs`: a preset is a full config that a user's file can
// override key by key. A user's file may name its base preset with a top-level `preset:` key.
#pragma once

#include <string>
#include <vector>

#include "libglvl/util/config.h"

namespace glvl {

struct PresetInfo {
  std::string name;
  std::string description;  // one line
};

// The presets, the default first.
std::vector<PresetInfo> Presets();
// The preset used when neither a config nor a preset is given.
std::string DefaultPresetName();
// The full config of preset `name`; throws std::invalid_argument listing the presets when unknown.
Config Preset(const std::string& name);

// The config a run uses: preset `preset_name` (or, when empty, the one the user's `preset:` key
// names, or DefaultPresetName()) with `user` merged over it. Giving both a `preset_name` and a
// different `preset:` key in the file is an error.
Config ResolveConfig(Config user, const std::string& preset_name = "");

}  // namespace glvl
