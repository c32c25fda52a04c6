#include "libglvl/util/options.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

// A small options struct with the parts the pattern serves: plain fields, an enum by its string
// table, and a nested block.
enum class Shape { kSquare, kRound };
constexpr EnumName<Shape> kShapeNames[] = {{Shape::kSquare, "square"}, {Shape::kRound, "round"}};

struct InnerOptions {
  int count = 3;
  bool IsValid(std::string* error) const {
    GLVL_REQUIRE(count >= 1, "InnerOptions.count", count, ">= 1");
    return true;
  }
};

struct OuterOptions {
  double size = 1.5;
  Shape shape = Shape::kSquare;
  InnerOptions inner;
  bool IsValid(std::string* error) const {
    GLVL_REQUIRE(size > 0, "OuterOptions.size", size, "> 0");
    return inner.IsValid(error);
  }
};

void Bind(Config& block, InnerOptions* o) { block.Read("count", &o->count); }

void Bind(Config& block, OuterOptions* o) {
  block.Read("size", &o->size);
  ReadEnum(block, "shape", &o->shape, kShapeNames);
  BindBlock(block, "inner", &o->inner);
}

TEST_CASE("Options: Bind() reads, writes the defaults back and checks", "[util]") {
  Config block = Config::Parse("size: 2.5\nshape: round\n", "run.yaml");
  const OuterOptions options = ReadOptions<OuterOptions>(block);
  CHECK(options.size == 2.5);
  CHECK(options.shape == Shape::kRound);
  CHECK(options.inner.count == 3);
  CHECK(block.ToYaml() == "size: 2.5\nshape: round\ninner:\n  count: 3\n");

  Config oval = Config::Parse("shape: oval\n", "run.yaml");
  GLVL_CHECK_THROWS(ReadOptions<OuterOptions>(oval), std::invalid_argument,
                    "run.yaml: shape = 'oval', must be one of square, round");
  Config typo = Config::Parse("inner: {cuont: 2}\n", "run.yaml");
  GLVL_CHECK_THROWS(ReadOptions<OuterOptions>(typo), std::invalid_argument,
                    "run.yaml: inner: unknown key 'cuont'; known keys: count");
  Config bad = Config::Parse("inner: {count: 0}\n", "run.yaml");
  GLVL_CHECK_THROWS(ReadOptions<OuterOptions>(bad), std::invalid_argument,
                    "run.yaml: inner: InnerOptions.count = 0, must be >= 1");
  Config negative = Config::Parse("size: -1\n", "run.yaml");
  GLVL_CHECK_THROWS(ReadOptions<OuterOptions>(negative), std::invalid_argument,
                    "run.yaml: OuterOptions.size = -1, must be > 0");
}

TEST_CASE("Options: WriteOptions gives the block that reads back to the same options", "[util]") {
  OuterOptions options;
  options.size = 0.1;
  options.shape = Shape::kRound;
  options.inner.count = 7;
  Config written = WriteOptions(options);
  CHECK(written.ToYaml() == "size: 0.1\nshape: round\ninner:\n  count: 7\n");
  Config again = Config::Parse(written.ToYaml(), "written.yaml");
  const OuterOptions read = ReadOptions<OuterOptions>(again);
  CHECK(read.size == 0.1);
  CHECK(read.shape == Shape::kRound);
  CHECK(read.inner.count == 7);
  CHECK(NameOf(Shape::kSquare, kShapeNames) == "square");
  CHECK(NamesOf(kShapeNames) == "square, round");
}

}  // namespace
}  // namespace glvl
