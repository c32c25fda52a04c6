#include "libglvl/util/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {

struct Config::State {
  YAML::Node node;
  std::string source;  // the file, or "<string>"
  std::string path;    // dotted path of this block inside the file, empty at the top
  std::set<std::string> known;
  std::map<std::string, std::shared_ptr<State>> children;
};

namespace {

// Lookups go through a const node: yaml-cpp's non-const operator[] may insert the key.
YAML::Node Lookup(const YAML::Node& node, const std::string& key) { return node[key]; }

// Doubles are written in the shortest form that reads back exactly (0.04, not 0.0400000000000001).
std::string FormatDouble(double value) {
  char buffer[64];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  std::string text = buffer;
  // Keep a decimal point so that the value reads back as a double, not an integer.
  if (std::isfinite(value) && text.find_first_of(".eE") == std::string::npos) text += ".0";
  return text;
}

std::string LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return "";
  return GLVL_MESSAGE(" (line " << mark.line + 1 << ")");
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a block";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    default:
      return "nothing";
  }
}

template <typename T>
const char* TypeName();
template <>
const char* TypeName<bool>() {
  return "true or false";
}
template <>
const char* TypeName<int>() {
  return "an integer";
}
template <>
const char* TypeName<double>() {
  return "a number";
}
template <>
const char* TypeName<std::string>() {
  return "a string";
}

template <typename T>
T ConvertScalar(const YAML::Node& node, const std::string& where) {
  if (node.IsScalar()) {
    if constexpr (std::is_same_v<T, double>) {
      double value = 0;
      if (ParseDouble(node.Scalar(), &value)) return value;
    } else {
      try {
        return node.as<T>();
      } catch (const YAML::Exception&) {
      }
    }
  }
  GLVL_THROW_ARG(where << " = " << Describe(node) << LineOf(node) << ", expected "
                       << TypeName<T>());
}

template <typename T>
void Decode(const YAML::Node& node, const std::string& where, T* value) {
  *value = ConvertScalar<T>(node, where);
}

template <typename T>
void Decode(const YAML::Node& node, const std::string& where, std::vector<T>* value) {
  if (!node.IsSequence()) {
    GLVL_THROW_ARG(where << " = " << Describe(node) << LineOf(node) << ", expected a list of "
                         << TypeName<T>() << " values, such as [1, 2]");
  }
  std::vector<T> items;
  for (std::size_t i = 0; i < node.size(); ++i) {
    items.push_back(ConvertScalar<T>(node[i], GLVL_MESSAGE(where << "[" << i << "]")));
  }
  *value = std::move(items);
}

YAML::Node Encode(bool value) { return YAML::Node(value); }
YAML::Node Encode(int value) { return YAML::Node(value); }
YAML::Node Encode(double value) { return YAML::Node(FormatDouble(value)); }
YAML::Node Encode(const std::string& value) { return YAML::Node(value); }
template <typename T>
YAML::Node Encode(const std::vector<T>& values) {
  YAML::Node node(YAML::NodeType::Sequence);
  for (const T& value : values) node.push_back(Encode(value));
  node.SetStyle(YAML::EmitterStyle::Flow);
  return node;
}

YAML::Node ParseOrThrow(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    GLVL_THROW_ARG(source << ":" << e.mark.line + 1 << ":" << e.mark.column + 1
                          << ": not valid YAML or JSON: " << e.msg);
  }
  if (root.IsNull()) return YAML::Node(YAML::NodeType::Map);  // an empty file is an empty config
  GLVL_CHECK_ARG(root.IsMap(), source
                                   << ": the top level must be a block of 'key: value' lines, not "
                                   << Describe(root));
  return root;
}

}  // namespace

Config::Config() : Config(std::make_shared<State>()) {
  state_->node = YAML::Node(YAML::NodeType::Map);
  state_->source = "<config>";
}

Config::Config(std::shared_ptr<State> state) : state_(std::move(state)) {}

Config Config::Load(const std::string& path) {
  std::ifstream file(path);
  GLVL_CHECK_IO(file.good(), "cannot open config file '" << path << "'");
  std::stringstream text;
  text << file.rdbuf();
  return Parse(text.str(), path);
}

Config Config::Parse(const std::string& text, const std::string& source) {
  auto state = std::make_shared<State>();
  state->node = ParseOrThrow(text, source);
  state->source = source;
  return Config(std::move(state));
}

std::string Config::Where() const {
  return state_->path.empty() ? state_->source : state_->source + ": " + state_->path;
}

std::string Config::Where(const std::string& key) const {
  return state_->source + ": " + (state_->path.empty() ? key : state_->path + "." + key);
}

bool Config::Has(const std::string& key) const { return Lookup(state_->node, key).IsDefined(); }

std::vector<std::string> Config::Keys() const {
  std::vector<std::string> keys;
  for (const auto& item : state_->node) keys.push_back(item.first.as<std::string>());
  return keys;
}

template <typename T>
void Config::Read(const std::string& key, T* value) {
  state_->known.insert(key);
  const YAML::Node node = Lookup(state_->node, key);
  if (node.IsDefined() && !node.IsNull()) {
    Decode(node, Where(key), value);
  } else {
    state_->node[key] = Encode(*value);
  }
}

template <typename T>
T Config::Require(const std::string& key) {
  state_->known.insert(key);
  const YAML::Node node = Lookup(state_->node, key);
  GLVL_CHECK_ARG(node.IsDefined() && !node.IsNull(),
                 Where() << ": missing required key '" << key << "'");
  T value{};
  Decode(node, Where(key), &value);
  return value;
}

template <typename T>
void Config::Set(const std::string& key, const T& value) {
  state_->node[key] = Encode(value);
}

#define GLVL_INSTANTIATE_CONFIG(T)                       \
  template void Config::Read<T>(const std::string&, T*); \
  template T Config::Require<T>(const std::string&);     \
  template void Config::Set<T>(const std::string&, const T&);
GLVL_INSTANTIATE_CONFIG(bool)
GLVL_INSTANTIATE_CONFIG(int)
GLVL_INSTANTIATE_CONFIG(double)
GLVL_INSTANTIATE_CONFIG(std::string)
GLVL_INSTANTIATE_CONFIG(std::vector<int>)
GLVL_INSTANTIATE_CONFIG(std::vector<double>)
GLVL_INSTANTIATE_CONFIG(std::vector<std::string>)
#undef GLVL_INSTANTIATE_CONFIG

Config Config::Block(const std::string& key) {
  state_->known.insert(key);
  auto found = state_->children.find(key);
  if (found == state_->children.end()) {
    const YAML::Node existing = Lookup(state_->node, key);
    if (!existing.IsDefined() || existing.IsNull()) {
      state_->node[key] = YAML::Node(YAML::NodeType::Map);
    }
    // A fresh variable: assigning to a yaml-cpp Node overwrites the node it refers to.
    const YAML::Node node = Lookup(state_->node, key);
    GLVL_CHECK_ARG(node.IsMap(), Where(key) << " = " << Describe(node) << LineOf(node)
                                            << ", expected a block of 'key: value' lines");
    auto child = std::make_shared<State>();
    child->node = node;
    child->source = state_->source;
    child->path = state_->path.empty() ? key : state_->path + "." + key;
    found = state_->children.emplace(key, std::move(child)).first;
  }
  return Config(found->second);
}

Config Config::Block(const std::string& key) const {
  // A parent holding a copy of the `key` entry alone: the non-const Block() then checks it and
  // names it, without this whole block being copied for one of its entries.
  Config parent;
  parent.state_->source = state_->source;
  parent.state_->path = state_->path;
  const YAML::Node node = Lookup(state_->node, key);
  if (node.IsDefined()) parent.state_->node[key] = YAML::Clone(node);
  return parent.Block(key);
}

Config Config::Clone() const {
  auto state = std::make_shared<State>();
  state->node = YAML::Clone(state_->node);
  state->source = state_->source;
  state->path = state_->path;
  return Config(std::move(state));
}

void Config::Accept(const std::string& key) { state_->known.insert(key); }

void Config::CheckNoUnknownKeys() const {
  std::vector<std::string> unknown;
  for (const std::string& key : Keys()) {
    if (state_->known.count(key) == 0) unknown.push_back("'" + key + "'");
  }
  if (unknown.empty()) return;
  GLVL_THROW_ARG(Where() << ": unknown key" << (unknown.size() > 1 ? "s " : " ") << Join(unknown)
                         << "; known keys: "
                         << (state_->known.empty() ? "none" : Join(state_->known)));
}

namespace {
// False when both blocks name a plugin and the names differ: the options of one plugin mean
// nothing to another, so such a block replaces the other whole.
bool SameName(const YAML::Node& a, const YAML::Node& b) {
  const YAML::Node name_a = Lookup(a, "name"), name_b = Lookup(b, "name");
  if (!name_a.IsDefined() || !name_b.IsDefined() || !name_a.IsScalar() || !name_b.IsScalar()) {
    return true;
  }
  return name_a.Scalar() == name_b.Scalar();
}

void MergeNodes(YAML::Node target, const YAML::Node& overrides) {
  for (const auto& item : overrides) {
    const std::string key = item.first.as<std::string>();
    YAML::Node existing = Lookup(target, key);
    if (existing.IsDefined() && existing.IsMap() && item.second.IsMap() &&
        SameName(existing, item.second)) {
      MergeNodes(existing, item.second);
    } else {
      target[key] = YAML::Clone(item.second);
    }
  }
}
}  // namespace

void Config::Merge(const Config& overrides) {
  if (overrides.state_->node.size() == 0) return;
  // In place: a cached child block's node is the same yaml-cpp node (a replaced block is assigned
  // through it), so blocks taken before see the merged values.
  MergeNodes(state_->node, overrides.state_->node);
  // Messages name both: "run.yaml (over preset 'sift'): detector.max_features = ...", or the
  // one file when both come from it.
  if (overrides.state_->source != state_->source) {
    state_->source = overrides.state_->source + " (over " + state_->source + ")";
  }
}

std::string Config::ToYaml() const {
  YAML::Emitter out;
  out << state_->node;
  return std::string(out.c_str()) + "\n";
}

void Config::Save(const std::string& path) const {
  std::ofstream file(path);
  GLVL_CHECK_IO(file.good(), "cannot write config file '" << path << "'");
  file << ToYaml();
  GLVL_CHECK_IO(file.good(), "error writing config file '" << path << "'");
}

}  // namespace glvl
