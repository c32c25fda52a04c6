// The Bind() pattern: an options struct lists its fields once, and reading, writing back and
// checking all follow from that list.
//
// Each options struct Foo (one config block) has a free function, found by argument-dependent
// lookup, that names every field once:
//
//   void Bind(Config& block, SiftOptions* o) {
//     block.Read("max_features", &o->max_features);
//     ReadEnum(block, "loss", &o->loss, kRobustLossNames);  // an enum, by its string table
//     BindBlock(block, "tiling", &o->tiling);                 // a nested options block
//   }
//
// and bool Foo::IsValid(std::string* error) const checks the values (GLVL_REQUIRE, check.h).
// Then:
//   ReadOptions<Foo>(block)  reads every field (an absent key keeps its default, which is written
//                            back, so the block ends up resolved), rejects unknown keys, and checks
//                            IsValid(); messages name the file and block: "run.yaml: ransac: ...".
//   WriteOptions(foo)        a block that holds every field of `foo` and reads back to it: Bind()
//                            reading into a copy from an empty block writes the copy's values.
// This is simulation_options.cc's pattern made general (COLMAP's OptionManager does the same
// with a registry of pointers; a function per struct keeps the list next to the struct's file).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/strings.h"

namespace glvl {

// One entry of an enum's string table: the value and its name in config files.
template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};

// The name of `value` in `table` (a config file's spelling).
template <typename Enum, std::size_t N>
std::string NameOf(Enum value, const EnumName<Enum> (&table)[N]) {
  for (const EnumName<Enum>& entry : table) {
    if (entry.value == value) return entry.name;
  }
  GLVL_CHECK(false);  // every value of an enum is in its table
  return "";
}

// The table's names, for messages: "magsac, usac, ransac".
template <typename Enum, std::size_t N>
std::string NamesOf(const EnumName<Enum> (&table)[N]) {
  std::vector<std::string> names;
  for (const EnumName<Enum>& entry : table) names.push_back(entry.name);
  return Join(names);
}

// Reads the enum at `key` by its name in `table`; an absent key writes the name of `*value`.
// An unknown name throws std::invalid_argument:
//   "run.yaml: ransac.method = 'prosac', must be one of magsac, usac, ransac".
template <typename Enum, std::size_t N>
void ReadEnum(Config& block, const std::string& key, Enum* value,
              const EnumName<Enum> (&table)[N]) {
  std::string name = NameOf(*value, table);
  block.Read(key, &name);
  for (const EnumName<Enum>& entry : table) {
    if (name == entry.name) {
      *value = entry.value;
      return;
    }
  }
  GLVL_THROW_ARG(block.Where(key) << " = '" << name << "', must be one of " << NamesOf(table));
}

// Reads `block` into `*options` (which holds the defaults, or the values to write back), rejects
// unknown keys and checks the result.
template <typename Options>
void ReadInto(Config& block, Options* options) {
  Bind(block, options);
  block.CheckNoUnknownKeys();
  ThrowIfInvalid(*options, block.Where());
}

template <typename Options>
Options ReadOptions(Config& block) {
  Options options;
  ReadInto(block, &options);
  return options;
}

template <typename Options>
Config WriteOptions(Options options) {
  Config block;
  Bind(block, &options);  // the block is empty: every Read() writes the value it holds
  return block;
}

// A nested options struct in its own sub-block `key` of `block`, read and checked as a whole.
template <typename Options>
void BindBlock(Config& block, const std::string& key, Options* options) {
  Config nested = block.Block(key);
  ReadInto(nested, options);
}

}  // namespace glvl
