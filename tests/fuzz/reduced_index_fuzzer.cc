// A region's kind of patch index file, loaded for the map and config it was built for: 15
// patches (50 m every 25 m), their global descriptors reduced to 4 values learned from 8 patches
// (DescriptorReduction) and kept as byte rows, the whole descriptors left in the file and read
// back for the re-ranking (PatchDescriptors::Load and Rank; index_fuzz_setup.h).
#include "tests/fuzz/index_fuzz_setup.h"

namespace {
glvl::fuzz::IndexSetup* setup = nullptr;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  setup = new glvl::fuzz::IndexSetup(
      "{tiling: {size: 50, stride: 25}, upsample: 1, descriptor_dims: 4, reduction_samples: 8}");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  glvl::fuzz::FuzzIndexBody(*setup, data, size);
  return 0;
}
