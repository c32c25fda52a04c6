// The benchmark's methods (bench/methods.yaml) and which of them run on each scene.
#include <string>
#include <vector>

#include "bench/bench.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/tracking/tracker.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "plugins/builtin_plugins.h"

namespace glvl::bench {

bool Method::IsValid(std::string* error) const {
  GLVL_REQUIRE(naive == preset.empty(), "Method.naive", naive,
               (naive ? "false with a preset" : "true without one") << " (" << name << ")");
  return true;
}

void Bind(Config& block, Method* method) {
  block.Read("preset", &method->preset);
  if (block.Has("overrides")) method->overrides = block.Block("overrides").ToYaml();
  block.Read("learned", &method->learned);
  block.Read("naive", &method->naive);
  block.Read("flann", &method->flann);
  block.Read("altitude", &method->altitude);
  block.Read("heading", &method->heading);
  block.Read("retrieval", &method->retrieval);
  block.Read("exhaustive", &method->exhaustive);
  block.Read("tracking", &method->tracking);
}

std::vector<Method> Methods() {
  // Read once: every part of the report asks for them.
  static const std::vector<Method> methods = [] {
    Config file = Config::Load(GLVL_BENCH_SOURCE_DIR "/bench/methods.yaml");
    std::vector<Method> all;
    for (const std::string& name : file.Keys()) {
      Config block = file.Block(name);
      Method method;
      method.name = name;
      ReadInto(block, &method);
      all.push_back(method);
    }
    return all;
  }();
  return methods;
}

Config MethodConfig(const Method& method) {
  Config config = Preset(method.preset);
  if (!method.overrides.empty()) {
    config.Merge(Config::Parse(method.overrides, "glvl-bench method " + method.name));
  }
  return config;
}

std::string ResolvedMethodYaml(const Method& method) {
  RegisterBuiltinPlugins();
  Config resolved = MethodConfig(method);
  LocalizerComponents::FromConfig(resolved);  // every default of every block written in
  TrackingOptions::FromConfig(resolved);
  return resolved.ToYaml();
}

std::vector<Method> MethodsFor(const Scene& scene) {
  std::vector<Method> methods;
  for (const Method& method : Methods()) {
    if (scene.sequential) {
      // Tracked, and cold on the same flights for the speed-up (not on the blackout copy).
      if (method.tracking ||
          (method.name == "xfeat-lightglue" && scene.blackout_end == 0)) {
        methods.push_back(method);
      }
    } else if (method.tracking) {
      continue;  // tracking needs a dense flight
    } else if (scene.copies > 0) {
      // Exhaustive search over 1,000 km2 would take an hour a frame.
      if (method.name == "sift" || (method.name == "sift-exhaustive" && scene.copies <= 64)) {
        methods.push_back(method);
      }
    } else if (scene.cross_date) {
      // Every preset, with and without a heading for the learned ones, and the naive baseline;
      // not the non-preset variants of the learned-plugin study.
      if (method.overrides.empty() && method.name != "sift-no-altitude") {
        methods.push_back(method);
      }
    } else if (method.name == "xfeat-lightglue" || !method.heading) {
      // The cross-date methods also where the same-source figures must hold (turku, brighton);
      // without a heading on the 1 m/px map, where the issue measured the rotation search.
      if (method.heading || scene.name == "turku-1m") methods.push_back(method);
    } else if (method.name == "sift-no-altitude") {
      if (scene.name == "turku-native") methods.push_back(method);
    } else if (method.learned) {
      // All of them where the targets are (turku-1m) and on the real frames; the two
      // learned end-to-end methods on the native map.
      if (scene.name == "turku-1m" || scene.name == "brighton" ||
          (scene.name == "turku-native" &&
           (method.name == "dnn-glvl" || method.name == "dnn-xfeat"))) {
        methods.push_back(method);
      }
    } else {
      methods.push_back(method);
    }
  }
  return methods;
}

Method FindMethod(const std::string& name) {
  for (const Method& method : Methods()) {
    if (method.name == name) return method;
  }
  GLVL_THROW_ARG("unknown method '" << name << "'");
}

}  // namespace glvl::bench
