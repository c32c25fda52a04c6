// Helpers shared by the plugin tests.
#pragma once

#include <memory>
#include <string>

#include "libglvl/feature/detector.h"
#include "plugins/orb/orb.h"
#include "plugins/sift/sift.h"

namespace glvl::test {

// Registers the sift and orb plugins (idempotent) and creates `name` from a block holding `yaml`.
inline std::unique_ptr<Detector> CreateDetector(const std::string& name,
                                                const std::string& yaml = "") {
  RegisterSiftPlugin(&DetectorRegistry());
  RegisterOrbPlugin(&DetectorRegistry());
  Config block = Config::Parse("name: " + name + "\n" + yaml, "test.yaml");
  return DetectorRegistry().Create(block);
}

}  // namespace glvl::test
