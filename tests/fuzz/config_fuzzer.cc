// A run's config file (YAML or JSON), resolved as glvl-localize resolves it: merged over its
// preset, then LocalizerComponents::FromConfig() (every plugin block given to its registry, the
// option blocks read and checked, unknown keys refused: what the Localizer's constructor does
// before it touches the map) and the tracking block.
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/presets.h"
#include "libglvl/tracking/tracker.h"
#include "plugins/builtin_plugins.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  RegisterBuiltinPlugins();
  const std::string path = fuzz::WriteInput("run.yaml", data, size);
  fuzz::ExpectContractErrors([&] {
    Config config = ResolveConfig(Config::Load(path));
    // The last input's plugins stay alive until this input's are made, so that a learned feature
    // model stays loaded (DnnModel::Get() caches the models in use). A LightGlue matcher still
    // loads its graph each time (45 ms).
    static LocalizerComponents last;
    last = LocalizerComponents::FromConfig(config);
    TrackingOptions::FromConfig(config);
  });
  return 0;
}

}  // namespace glvl
