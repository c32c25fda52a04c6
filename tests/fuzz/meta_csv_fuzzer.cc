// A per-frame metadata CSV (--meta: altitude, heading, position prior per frame).
#include "libglvl/camera/frame_meta.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("meta.csv", data, size);
  fuzz::ExpectContractErrors([&] {
    for (const auto& [frame, meta] : ReadFrameMetaCsv(path)) meta.ToString();
  });
  return 0;
}

}  // namespace glvl
