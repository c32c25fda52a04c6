// A patch index file (glvl-localize --index), loaded for the map and config it was built for:
// two patches, their global descriptors whole (index_fuzz_setup.h).
#include "tests/fuzz/index_fuzz_setup.h"

namespace {
glvl::fuzz::IndexSetup* setup = nullptr;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  setup = new glvl::fuzz::IndexSetup("{tiling: {size: 100, stride: 50}, upsample: 1}");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  glvl::fuzz::FuzzIndexBody(*setup, data, size);
  return 0;
}
