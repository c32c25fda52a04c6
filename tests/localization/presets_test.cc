#include "libglvl/localization/presets.h"

#include <stdexcept>

#include "libglvl/localization/localizer.h"
#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("Presets: every preset builds a localizer", "[localization]") {
  test::TempDir dir;
  const GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {500, 400}, 0.5, 8);
  RegisterBuiltinPlugins();
  REQUIRE(Presets().size() >= 4);
  CHECK(Presets().front().name == DefaultPresetName());
  for (const PresetInfo& preset : Presets()) {
    CAPTURE(preset.name);
    CHECK_FALSE(preset.description.empty());
    Localizer localizer(map, ResolveConfig(Config(), preset.name));
    CHECK(localizer.config().ToYaml().find("preset: " + preset.name) != std::string::npos);
  }
}

TEST_CASE("Presets: a user's file overrides its preset key by key", "[localization]") {
  Config resolved =
      ResolveConfig(Config::Parse("preset: orb\ndetector: {max_features: 123}\n", "mine.yaml"));
  Config detector = resolved.Block("detector");
  CHECK(detector.Require<std::string>("name") == "orb");
  CHECK(detector.Require<int>("max_features") == 123);
  CHECK(resolved.Require<std::string>("preset") == "orb");
  CHECK(ResolveConfig(Config()).Require<std::string>("preset") == DefaultPresetName());
  CHECK(DefaultPresetName() == "xfeat-lightglue");
  GLVL_CHECK_THROWS(ResolveConfig(Config(), "superglue"), std::invalid_argument,
                    "unknown preset 'superglue'; presets: xfeat-lightglue, sift, orb");
  GLVL_CHECK_THROWS(ResolveConfig(Config::Parse("preset: orb\n", "mine.yaml"), "sift"),
                    std::invalid_argument, "mine.yaml: preset = 'orb' but the preset 'sift'");
}

}  // namespace
}  // namespace glvl
