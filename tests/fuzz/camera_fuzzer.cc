// A camera file (--camera: YAML or JSON intrinsics), loaded and used: resized to another image
// size and undistorting a point, as a frame's set-up does.
#include "libglvl/camera/camera.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("camera.yaml", data, size);
  fuzz::ExpectContractErrors([&] {
    const Camera camera = Camera::Load(path);
    const Camera half = camera.Resized(camera.width / 2 + 1, camera.height / 2 + 1);
    half.Undistort({{0.0, 0.0}, {half.cx, half.cy}, {half.width - 1.0, half.height - 1.0}});
  });
  return 0;
}

}  // namespace glvl
