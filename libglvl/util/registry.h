// Registry<T>: creates an implementation of interface T by name from a config block.
//
// Plugins register themselves explicitly, as GDAL drivers do (GDALRegister_GTiff()), through a
// function such as RegisterSiftPlugin(); registering the same name again replaces the factory, so
// registration is idempotent. There are no static self-registering objects: linkers drop them
// from static libraries.
//
//   Config block = config.Block("detector");            // { name: sift, max_features: 2000 }
//   std::unique_ptr<Detector> detector = DetectorRegistry().Create(block);
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/strings.h"

namespace glvl {

template <typename T>
class Registry {
 public:
  // Builds an instance from its block. The factory reads its options with Config::Read();
  // Create() then rejects any key it did not read.
  using Factory = std::function<std::unique_ptr<T>(Config& block)>;

  // `kind` names what is registered, for messages ("detector", "retriever").
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  void Register(const std::string& name, const std::string& description, Factory factory) {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_[name] = Entry{description, std::move(factory)};
  }

  // Removes `name` (nothing when it is not registered): for a plugin that a test registers.
  void Unregister(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.erase(name);
  }

  bool Has(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_.count(name) > 0;
  }

  // Registered names, sorted.
  std::vector<std::string> Names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& [name, entry] : entries_) names.push_back(name);
    return names;
  }

  // One-line description of a registered name.
  std::string Description(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(name);
    GLVL_CHECK_ARG(it != entries_.end(), UnknownMessage(name, "registry"));
    return it->second.description;
  }

  // Creates the implementation named by the block's `name` key. Throws std::invalid_argument when
  // the name is missing or unknown (listing the registered names) or the block has unknown keys.
  std::unique_ptr<T> Create(Config& block) const {
    GLVL_CHECK_ARG(block.Has("name"), block.Where() << ": missing key 'name' (the " << kind_
                                                    << " to use); registered: " << Join(Names()));
    const std::string name = block.Require<std::string>("name");
    Factory factory;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = entries_.find(name);
      GLVL_CHECK_ARG(it != entries_.end(), UnknownMessage(name, block.Where("name")));
      factory = it->second.factory;
    }
    std::unique_ptr<T> instance = factory(block);
    block.CheckNoUnknownKeys();
    return instance;
  }

 private:
  struct Entry {
    std::string description;
    Factory factory;
  };

  // Called with mutex_ held or not: builds the list from entries_ directly.
  std::string UnknownMessage(const std::string& name, const std::string& where) const {
    std::vector<std::string> names;
    for (const auto& [known, entry] : entries_) names.push_back(known);
    return GLVL_MESSAGE(where << ": unknown " << kind_ << " '" << name
                              << "'; registered: " << (names.empty() ? "none" : Join(names)));
  }

  std::string kind_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

}  // namespace glvl
