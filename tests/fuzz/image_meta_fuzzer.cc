// A frame's own metadata: EXIF FocalLengthIn35mmFilm and DJI's XMP tags (altitude, gimbal
// angles), read through GDAL from the image file. The seeds are JPEGs with a DJI photo's EXIF and
// XMP segments.
#include "libglvl/camera/frame_meta.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("frame.jpg", data, size);
  fuzz::ExpectContractErrors([&] { ReadImageMeta(path).ToString(); });
  return 0;
}

}  // namespace glvl
