#include "libglvl/util/config.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("Config: plain YAML without a header, with comments and flow lists", "[util]") {
  Config config = Config::Parse(R"(
# a comment on its own line
detector:
  name: sift        # trailing comment
  max_features: 2000
  contrast_threshold: 0.03
  octaves: [1, 2, 3]
  weights: [0.5, 1.5]
  upright: true
label: "hello: world"
)",
                                "run.yaml");
  Config detector = config.Block("detector");
  CHECK(detector.Require<std::string>("name") == "sift");
  CHECK(detector.Get("max_features", 10) == 2000);
  CHECK(detector.Get("contrast_threshold", 0.04) == Approx(0.03));
  CHECK(detector.Get("octaves", std::vector<int>{}) == std::vector<int>{1, 2, 3});
  CHECK(detector.Get("weights", std::vector<double>{}) == std::vector<double>{0.5, 1.5});
  CHECK(detector.Get("upright", false) == true);
  CHECK(config.Get<std::string>("label", "") == "hello: world");
}

TEST_CASE("Config: JSON loads like YAML", "[util]") {
  Config config = Config::Parse(R"({"detector": {"name": "orb", "max_features": 500,
                                     "scale": 1.2, "list": ["a", "b"]}})",
                                "run.json");
  Config detector = config.Block("detector");
  CHECK(detector.Require<std::string>("name") == "orb");
  CHECK(detector.Get("max_features", 0) == 500);
  CHECK(detector.Get("scale", 0.0) == Approx(1.2));
  CHECK(detector.Get("list", std::vector<std::string>{}) == std::vector<std::string>{"a", "b"});
}

TEST_CASE("Config: files load and a missing file names its path", "[util]") {
  test::TempDir dir;
  test::WriteText(dir.File("a.yaml"), "top_k: 7\n");
  CHECK(Config::Load(dir.File("a.yaml")).Get("top_k", 1) == 7);
  GLVL_CHECK_THROWS(Config::Load(dir.File("missing.yaml")), std::runtime_error, "missing.yaml");
}

TEST_CASE("Config: absent keys take the default and are written back", "[util]") {
  Config config;
  Config matcher = config.Block("matcher");
  CHECK(matcher.Get("ratio", 0.8) == Approx(0.8));
  CHECK(matcher.Get<std::string>("name", "flann") == "flann");
  CHECK(matcher.Get("mutual", true) == true);
  // The resolved config reads back with the same values and no extra precision digits.
  const std::string yaml = config.ToYaml();
  CHECK(yaml.find("ratio: 0.8\n") != std::string::npos);
  Config reread = Config::Parse(yaml);
  Config block = reread.Block("matcher");
  CHECK(block.Require<double>("ratio") == 0.8);
  CHECK(block.Require<std::string>("name") == "flann");
  CHECK(block.Require<bool>("mutual") == true);
}

TEST_CASE("Config: doubles round-trip exactly through the resolved YAML", "[util]") {
  const double value = GENERATE(0.1, 1.0 / 3.0, 1e-12, 12345.678, 3.0, -2.5e300);
  Config config;
  config.Set("x", value);
  CHECK(Config::Parse(config.ToYaml()).Require<double>("x") == value);
}

TEST_CASE("Config: a wrong type names the key, the value and the line", "[util]") {
  Config config = Config::Parse("detector:\n  name: sift\n  max_features: lots\n", "run.yaml");
  Config detector = config.Block("detector");
  int max_features = 4000;
  GLVL_CHECK_THROWS(detector.Read("max_features", &max_features), std::invalid_argument,
                    "run.yaml: detector.max_features = 'lots' (line 3), expected an integer");
  double ratio = 0;
  Config other = Config::Parse("ratio: [1, 2]\n", "b.yaml");
  GLVL_CHECK_THROWS(other.Read("ratio", &ratio), std::invalid_argument,
                    "b.yaml: ratio = a list (line 1), expected a number");
  bool flag = false;
  Config third = Config::Parse("flag: maybe\n", "c.yaml");
  GLVL_CHECK_THROWS(third.Read("flag", &flag), std::invalid_argument, "expected true or false");
  GLVL_CHECK_THROWS(Config::Parse("detector: 3\n", "d.yaml").Block("detector"),
                    std::invalid_argument, "d.yaml: detector = '3' (line 1), expected a block");
}

TEST_CASE("Config: unknown keys are rejected with the list of known keys", "[util]") {
  Config config = Config::Parse("detector:\n  name: sift\n  max_feature: 10\n", "run.yaml");
  Config detector = config.Block("detector");
  detector.Accept("name");
  int max_features = 4000;
  detector.Read("max_features", &max_features);
  GLVL_CHECK_THROWS(
      detector.CheckNoUnknownKeys(), std::invalid_argument,
      "run.yaml: detector: unknown key 'max_feature'; known keys: max_features, name");
  // The top level knows only "detector" so far.
  config.CheckNoUnknownKeys();
}

TEST_CASE("Config: malformed text names the file, line and column", "[util]") {
  GLVL_CHECK_THROWS(Config::Parse("a: [1, 2\nb: 3\n", "bad.yaml"), std::invalid_argument,
                    "bad.yaml:");
  GLVL_CHECK_THROWS(Config::Parse("- 1\n- 2\n", "list.yaml"), std::invalid_argument,
                    "list.yaml: the top level must be a block");
  CHECK(Config::Parse("", "empty.yaml").Keys().empty());
}

TEST_CASE("Config: Merge overlays a user's file on a preset", "[util]") {
  Config preset = Config::Parse("detector:\n  name: sift\n  max_features: 4000\ntop_k: 5\n");
  Config user = Config::Parse("detector:\n  max_features: 800\nextra: 1\n", "user.yaml");
  preset.Merge(user);
  Config detector = preset.Block("detector");
  CHECK(detector.Require<std::string>("name") == "sift");
  CHECK(detector.Require<int>("max_features") == 800);
  CHECK(preset.Require<int>("top_k") == 5);
  CHECK(preset.Require<int>("extra") == 1);
}

TEST_CASE("Config: messages after a Merge name both sources, or the one file", "[util]") {
  Config preset = Config::Parse("top_k: 5\n", "preset 'sift'");
  preset.Merge(Config::Parse("top_k: x\n", "run.yaml"));
  GLVL_CHECK_THROWS(preset.Require<int>("top_k"), std::invalid_argument,
                    "run.yaml (over preset 'sift'): top_k = 'x'");
  // Two blocks of one file (a scene `like` another): the file once.
  Config same = Config::Parse("a: 1\n", "scenes.yaml");
  same.Merge(Config::Parse("a: y\n", "scenes.yaml"));
  GLVL_CHECK_THROWS(same.Require<int>("a"), std::invalid_argument, "scenes.yaml: a = 'y'");
}

TEST_CASE("Config: Merge replaces a block that names another plugin", "[util]") {
  Config preset = Config::Parse("detector:\n  name: sift\n  contrast_threshold: 0.01\n");
  preset.Merge(Config::Parse("detector:\n  name: orb\n  fast_threshold: 9\n", "user.yaml"));
  Config detector = preset.Block("detector");
  CHECK(detector.Keys() == std::vector<std::string>{"name", "fast_threshold"});
  CHECK(detector.Require<std::string>("name") == "orb");
}

TEST_CASE("Config: blocks taken before a Merge see the merged values", "[util]") {
  Config preset = Config::Parse("detector:\n  name: sift\n  max_features: 4000\n");
  Config detector = preset.Block("detector");
  CHECK(detector.Get("max_features", 0) == 4000);
  preset.Merge(Config::Parse("detector:\n  max_features: 800\n", "user.yaml"));
  CHECK(detector.Require<int>("max_features") == 800);
  // A block that names another plugin replaces the old one whole, under the same handle.
  preset.Merge(Config::Parse("detector:\n  name: orb\n", "user.yaml"));
  CHECK(detector.Keys() == std::vector<std::string>{"name"});
  CHECK(preset.Block("detector").Require<std::string>("name") == "orb");
}

TEST_CASE("Config: Clone is an independent tree; a const block reads a copy", "[util]") {
  Config config = Config::Parse("detector:\n  name: sift\n", "run.yaml");
  Config clone = config.Clone();
  clone.Block("detector").Set("max_features", 800);
  clone.Set("top_k", 3);
  CHECK(config.ToYaml() == "detector:\n  name: sift\n");
  CHECK(clone.Block("detector").Require<int>("max_features") == 800);
  // The clone's messages still name where its values came from.
  GLVL_CHECK_THROWS(clone.Block("detector").Require<int>("name"), std::invalid_argument,
                    "run.yaml: detector.name = 'sift'");
  // Reading a const block's sub-block writes no default into it and marks no key.
  const Config& view = config;
  Config detector = view.Block("detector");
  CHECK(detector.Get("max_features", 4000) == 4000);
  CHECK(detector.Has("max_features"));
  CHECK_FALSE(config.Block("detector").Has("max_features"));
  CHECK(view.Block("absent").Keys().empty());
  CHECK_FALSE(config.Has("absent"));
  const Config scalar = Config::Parse("a: 1\n", "r.yaml");
  GLVL_CHECK_THROWS(scalar.Block("a"), std::invalid_argument, "r.yaml: a = '1'");
  // A nested block keeps its dotted path in messages.
  const Config nested = Config::Parse("outer: {inner: {k: x}}\n", "r.yaml");
  GLVL_CHECK_THROWS(nested.Block("outer").Block("inner").Require<int>("k"), std::invalid_argument,
                    "r.yaml: outer.inner.k = 'x'");
}

TEST_CASE("Config: a required key that is absent is an error", "[util]") {
  Config config = Config::Parse("a: 1\n", "r.yaml");
  GLVL_CHECK_THROWS(config.Require<std::string>("name"), std::invalid_argument,
                    "r.yaml: missing required key 'name'");
}

}  // namespace
}  // namespace glvl
