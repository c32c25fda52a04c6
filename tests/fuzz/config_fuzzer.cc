// A run's config file (YAML or JSON), resolved as glvl-localize resolves it: merged over its
// preset, every plugin block given to its registry, the option blocks read and checked, unknown
// keys refused. What the Localizer's constructor does before it touches the map.
#include <memory>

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
    // The last input's plugins stay alive until this input's are made, so that a learned model
    // stays loaded (DnnModel::Get() caches the models in use) and each run costs microseconds.
    static std::unique_ptr<Detector> detector;
    static std::unique_ptr<Matcher> matcher;
    static std::unique_ptr<GlobalDescriptor> retriever;
    Config detector_block = config.Block("detector");
    detector = DetectorRegistry().Create(detector_block);
    Config matcher_block = config.Block("matcher");
    matcher = MatcherRegistry().Create(matcher_block);
    Config retriever_block = config.Block("retriever");
    retriever = GlobalDescriptorRegistry().Create(retriever_block);
    LocalizerOptions::FromConfig(config);
    TrackingOptions::FromConfig(config);
    config.Accept("preset");
    config.CheckNoUnknownKeys();
  });
  return 0;
}

}  // namespace glvl
