// A ground-truth CSV (--truth: frame, lat, lon), as the evaluation reads it.
#include "libglvl/localization/evaluation.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("truth.csv", data, size);
  fuzz::ExpectContractErrors([&] { ReadTruthCsv(path); });
  return 0;
}

}  // namespace glvl
