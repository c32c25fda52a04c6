// A tile-set CSV (--map tiles.csv: file name and corners per tile), opened as a map. The scratch
// folder holds one real tile, tile.png, which the seeds list, so the mosaic is built too.
#include <opencv2/imgcodecs.hpp>

#include "libglvl/georef/geo_map.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  cv::Mat tile(32, 32, CV_8UC3);
  cv::randu(tile, 0, 255);
  cv::imwrite(fuzz::ScratchDir() + "/tile.png", tile);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("tiles.csv", data, size);
  fuzz::ExpectContractErrors([&] {
    const GeoMap map = GeoMap::Open(path);
    map.Read({0, 0, std::min(map.width(), 16), std::min(map.height(), 16)});
  });
  return 0;
}

}  // namespace glvl
