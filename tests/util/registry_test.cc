#include "libglvl/util/registry.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

struct Shape {
  virtual ~Shape() = default;
  virtual double Area() const = 0;
};

struct Square : Shape {
  double side = 1;
  double Area() const override { return side * side; }
};

TEST_CASE("Registry: creates by name with options from the block", "[util]") {
  Registry<Shape> registry("shape");
  registry.Register("square", "a square", [](Config& block) {
    auto square = std::make_unique<Square>();
    block.Read("side", &square->side);
    return square;
  });
  Config block = Config::Parse("name: square\nside: 3\n");
  CHECK(registry.Create(block)->Area() == 9.0);
  CHECK(registry.Names() == std::vector<std::string>{"square"});
  CHECK(registry.Description("square") == "a square");
}

TEST_CASE("Registry: registering twice is harmless", "[util]") {
  Registry<Shape> registry("shape");
  for (int i = 0; i < 2; ++i) {
    registry.Register("square", "a square", [](Config&) { return std::make_unique<Square>(); });
  }
  CHECK(registry.Names().size() == 1);
  registry.Unregister("square");
  CHECK_FALSE(registry.Has("square"));
  registry.Unregister("square");  // not registered: nothing happens
  CHECK(registry.Names().empty());
}

TEST_CASE("Registry: unknown name, missing name and unknown option are errors", "[util]") {
  Registry<Shape> registry("shape");
  registry.Register("square", "a square", [](Config& block) {
    auto square = std::make_unique<Square>();
    block.Read("side", &square->side);
    return square;
  });
  registry.Register("circle", "a circle", [](Config&) { return std::make_unique<Square>(); });
  Config unknown = Config::Parse("shape:\n  name: triangle\n", "run.yaml").Block("shape");
  GLVL_CHECK_THROWS(registry.Create(unknown), std::invalid_argument,
                    "run.yaml: shape.name: unknown shape 'triangle'; registered: circle, square");
  Config missing = Config::Parse("shape:\n  side: 2\n", "run.yaml").Block("shape");
  GLVL_CHECK_THROWS(
      registry.Create(missing), std::invalid_argument,
      "run.yaml: shape: missing key 'name' (the shape to use); registered: circle, square");
  Config typo = Config::Parse("shape:\n  name: square\n  sides: 2\n", "run.yaml").Block("shape");
  GLVL_CHECK_THROWS(registry.Create(typo), std::invalid_argument,
                    "run.yaml: shape: unknown key 'sides'; known keys: name, side");
}

}  // namespace
}  // namespace glvl
