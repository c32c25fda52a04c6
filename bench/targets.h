// The benchmark's targets: what each scene and method should reach, measured against the rows.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace glvl::bench {

struct Target {
  std::string what;
  std::string measured;
  bool evaluated = false;
  bool met = false;
  std::string note;  // by how much it is missed
};

// Every target, in the report's order: cross-date, same-source, against the naive baseline,
// scaling, learned plugins.
std::vector<Target> Targets(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows);
// The presets the preset-dependent targets are evaluated for: the best one and the default.
std::vector<std::string> TargetPresets(const std::vector<RowResult>& rows);
// The preset with the highest within-5 m share on BestPresetScene(), then the fastest (among
// targets.yaml's best_preset.candidates).
std::string BestPreset(const std::vector<RowResult>& rows);
const std::string& BestPresetScene();

}  // namespace glvl::bench
