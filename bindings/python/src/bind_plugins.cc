// The plugin registries: what can be named in a config's detector, matcher and retriever blocks.
#include <pybind11/stl.h>

#include "common.h"
#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/retrieval/global_descriptor.h"
#include "libglvl/util/check.h"
#include "plugins/builtin_plugins.h"

namespace glvl::python {
namespace {

using namespace pybind11::literals;

// Calls `function` with the registry of `kind`: "detector", "matcher" or "retriever".
template <typename Function>
auto WithRegistry(const std::string& kind, Function function) {
  if (kind == "detector") return function(DetectorRegistry());
  if (kind == "matcher") return function(MatcherRegistry());
  if (kind == "retriever") return function(GlobalDescriptorRegistry());
  GLVL_THROW_ARG("unknown registry '" << kind << "'; registries: detector, matcher, retriever");
}

}  // namespace

void BindPlugins(py::module_& m) {
  m.def("register_builtin_plugins", &RegisterBuiltinPlugins,
        "Registers the plugins that ship with glvl (done at import; idempotent).");
  m.def(
      "registered_names",
      [](const std::string& kind) {
        return WithRegistry(kind, [](const auto& registry) { return registry.Names(); });
      },
      "kind"_a,
      "Sorted names registered for `kind`: 'detector', 'matcher' or 'retriever'. See "
      "glvl.registry for the friendlier form.");
  m.def(
      "registered_description",
      [](const std::string& kind, const std::string& name) {
        return WithRegistry(kind, [&](const auto& registry) { return registry.Description(name); });
      },
      "kind"_a, "name"_a, "The one-line description of a registered name; ValueError if unknown.");
}

}  // namespace glvl::python
