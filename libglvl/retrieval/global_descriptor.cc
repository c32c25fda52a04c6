#include "libglvl/retrieval/global_descriptor.h"

#include <memory>

#include "libglvl/retrieval/vlad.h"

namespace glvl {

// Defined in vlad.cc.
std::unique_ptr<GlobalDescriptor> CreateVlad(const VladOptions& options);

namespace {

class Exhaustive : public GlobalDescriptor {
 public:
  std::string Name() const override { return "exhaustive"; }
  bool DescribesPixels() const override { return false; }
  bool ConcurrentDescribe() const override { return true; }
  cv::Mat Describe(const cv::Mat&, const Features&) const override { return {}; }
};

}  // namespace

Registry<GlobalDescriptor>& GlobalDescriptorRegistry() {
  static Registry<GlobalDescriptor> registry("retriever");
  return registry;
}

void RegisterBuiltinRetrievers(Registry<GlobalDescriptor>* registry) {
  registry->Register("exhaustive", "no retrieval: every map patch is matched",
                     [](Config&) { return std::make_unique<Exhaustive>(); });
  registry->Register("vlad", "VLAD of the local descriptors, vocabulary learned on the map",
                     [](Config& block) { return CreateVlad(VladOptions::FromConfig(block)); });
}

}  // namespace glvl
