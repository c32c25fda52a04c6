// Config: nested blocks of options read from a YAML or JSON file.
//
// A Config is a value: copying one gives a handle on the same tree (as a YAML::Node does), and
// Clone() gives an independent tree. Functions that only look at a config take `const Config&`
// and read a Clone(); a const block's Block() is a copy too, so reading it changes nothing.
// The one shared view on purpose is Block() on a non-const block: what an options struct reads
// through it (and the defaults it writes back) shows in the whole tree.
//
// A config is a tree of blocks (maps). Options structs read their fields from a block with
// Read(), which type-checks the value and, when the key is absent, writes the default back, so
// that after reading, the tree is the fully resolved configuration that a run saves beside its
// outputs (as hloc does). Every key that is read is remembered; CheckNoUnknownKeys() then rejects
// typos with a message listing the keys that block accepts.
//
// Files are parsed with yaml-cpp rather than cv::FileStorage: OpenCV 4.6 rejects YAML that does
// not start with its non-standard "%YAML:1.0" line and reads `true` as a string. yaml-cpp takes
// YAML as people write it (comments, flow lists such as [1, 2], no header) and JSON, which is YAML.
//
//   Config config = Config::Load("run.yaml");
//   Config detector = config.Block("detector");
//   int max_features = 4000;
//   detector.Read("max_features", &max_features);
//   detector.CheckNoUnknownKeys();
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace glvl {

class Config {
 public:
  // An empty block.
  Config();

  // Loads a YAML or JSON file. Throws std::runtime_error when it cannot be read and
  // std::invalid_argument, naming file, line and column, when it does not parse or its top level
  // is not a map.
  static Config Load(const std::string& path);

  // Parses YAML or JSON text; `source` names it in messages.
  static Config Parse(const std::string& text, const std::string& source = "<string>");

  // Where this block comes from, for messages: "run.yaml: detector".
  std::string Where() const;
  // The dotted path of `key` in this block, for messages: "run.yaml: detector.max_features".
  std::string Where(const std::string& key) const;

  bool Has(const std::string& key) const;
  // The keys present in this block, in file order.
  std::vector<std::string> Keys() const;

  // Reads `key` into `*value`. When the key is absent, `*value` keeps its (default) value and is
  // written into the block. A value of the wrong type throws std::invalid_argument naming the key.
  // Supported types: bool, int, double, std::string, std::vector<int>, std::vector<double>,
  // std::vector<std::string>.
  template <typename T>
  void Read(const std::string& key, T* value);

  // Reads `key`, or returns `default_value` (and writes it into the block) when it is absent.
  template <typename T>
  T Get(const std::string& key, T default_value) {
    Read(key, &default_value);
    return default_value;
  }

  // Reads a key that must be present.
  template <typename T>
  T Require(const std::string& key);

  // Sets `key` to `value`, replacing what was there.
  template <typename T>
  void Set(const std::string& key, const T& value);

  // The nested block at `key`, created empty when absent. Both share storage: what is read or
  // written through the returned block shows in this one. Throws when `key` holds a non-map.
  Config Block(const std::string& key);
  // The nested block at `key` as an independent copy (empty when absent): this block is const,
  // so reading the copy writes nothing into it.
  Config Block(const std::string& key) const;

  // An independent deep copy of this block: the same values, source and path (for messages), and
  // no record of which keys were read.
  Config Clone() const;

  // Marks `key` as accepted without reading it (for a key that another component reads).
  void Accept(const std::string& key);

  // Throws std::invalid_argument when the block holds a key that was neither read nor accepted:
  //   "run.yaml: detector: unknown key 'max_feature'; known keys: contrast_threshold, max_features,
  //   name"
  void CheckNoUnknownKeys() const;

  // Overlays `overrides` on this block, recursively: a key in both whose values are both blocks
  // is merged, unless the two blocks have different `name`s (another plugin: its block replaces
  // this one whole); any other key of `overrides` replaces or adds. Used to apply a user's file
  // on top of a preset. Messages then name both sources: "run.yaml (over preset 'sift')", or
  // the file once when both blocks come from the same one ("scenes.yaml: ...").
  // Blocks taken before the merge see the merged values.
  void Merge(const Config& overrides);

  // The block as YAML text; Save() writes it to a file.
  std::string ToYaml() const;
  void Save(const std::string& path) const;

 private:
  struct State;
  explicit Config(std::shared_ptr<State> state);
  std::shared_ptr<State> state_;
};

}  // namespace glvl
