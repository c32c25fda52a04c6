// The benchmark's methods (bench/methods.yaml); each scene names those it runs (bench/scenes.yaml).
#include <stdexcept>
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
  for (const std::string& name : scene.methods) methods.push_back(FindMethod(name));
  return methods;
}

Method FindMethod(const std::string& name) {
  for (const Method& method : Methods()) {
    if (method.name == name) return method;
  }
  GLVL_THROW_ARG("unknown method '" << name << "'");
}

void RequireMethod(const std::string& name, const std::string& where) {
  try {
    FindMethod(name);
  } catch (const std::invalid_argument& e) {
    GLVL_THROW_ARG(where << ": " << e.what() << " (bench/methods.yaml)");
  }
}

}  // namespace glvl::bench
