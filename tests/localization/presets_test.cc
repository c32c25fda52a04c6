#include "libglvl/localization/presets.h"

#include <stdexcept>

#include "libglvl/estimators/homography.h"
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

TEST_CASE("Presets: a detector, a matcher and a retriever each; only ORB's ask for more inliers",
          "[localization]") {
  for (const PresetInfo& preset : Presets()) {
    CAPTURE(preset.name);
    Config config = Preset(preset.name);
    for (const char* stage : {"detector", "matcher", "retriever"}) CHECK(config.Has(stage));
    const bool orb = preset.name.rfind("orb", 0) == 0;
    REQUIRE(config.Has("ransac") == orb);
    if (orb) CHECK(config.Block("ransac").Require<int>("min_inliers") == 12);
    CHECK(config.Has("localizer") == (preset.name.find("exhaustive") != std::string::npos ||
                                      preset.name == "xfeat-lightglue" ||
                                      preset.name.rfind("dnn-glvl", 0) == 0 &&
                                          preset.name != "dnn-glvl-sift"));
  }
  CHECK(RansacOptions().min_inliers == 10);  // what the other presets use
}

}  // namespace
}  // namespace glvl
