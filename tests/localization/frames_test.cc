#include "libglvl/localization/frames.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

#include "libglvl/localization/presets.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

// A PNG whose header claims `width` x `height` pixels and holds no image data.
void WritePngHeader(const std::string& path, std::uint32_t width, std::uint32_t height) {
  const auto be32 = [](std::uint32_t v) {
    return std::vector<unsigned char>{static_cast<unsigned char>(v >> 24),
                                      static_cast<unsigned char>(v >> 16),
                                      static_cast<unsigned char>(v >> 8),
                                      static_cast<unsigned char>(v)};
  };
  std::vector<unsigned char> bytes = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13,
                                      'I', 'H', 'D', 'R'};
  for (std::uint32_t v : {width, height}) {
    const std::vector<unsigned char> b = be32(v);
    bytes.insert(bytes.end(), b.begin(), b.end());
  }
  bytes.insert(bytes.end(), {8, 2, 0, 0, 0, 0, 0, 0, 0});  // 8-bit RGB; CRC left wrong
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

struct Brighton {
  test::TempDir dir;
  Localizer localizer{(RegisterBuiltinPlugins(),
                       GeoMap::Open(test::SourcePath("data/brighton/map/odm_orthophoto.tif"))),
                      ResolveConfig(Config::Parse("preset: sift\n"))};
  std::string Frame(const std::string& name) {
    const std::string path = dir.File(name);
    fs::copy_file(test::SourcePath("data/brighton/frames/" + name), path);
    return path;
  }
};

TEST_CASE("LocalizeFlight: frames in order, each with its merged metadata; a bad one costs one",
          "[localization]") {
  Brighton b;
  Flight flight;
  flight.frames = {b.Frame("DJI_0031.JPG"), b.dir.File("huge.png"), b.dir.File("broken.jpg"),
                   b.Frame("DJI_0032.JPG")};
  WritePngHeader(flight.frames[1], 100000, 100000);
  std::ofstream(flight.frames[2]) << "garbage";
  flight.camera = Camera::Load(test::SourcePath("data/brighton/camera.yaml"));
  std::vector<std::size_t> progress;
  const std::vector<FrameResult> results =
      LocalizeFlight(b.localizer, flight, [&](std::size_t done, std::size_t total) {
        CHECK(total == 4);
        progress.push_back(done);
      });
  CHECK(progress == std::vector<std::size_t>{0, 1, 2, 3, 4});
  REQUIRE(results.size() == 4);
  CHECK(results[0].frame == "DJI_0031.JPG");
  CHECK(results[0].fix.success);
  CHECK(results[3].fix.success);
  CHECK_FALSE(results[1].fix.success);  // OpenCV refuses 10^10 pixels: a reason, not a crash
  CHECK(results[1].fix.reason.rfind("cannot read the image", 0) == 0);
  CHECK(results[2].fix.reason == "cannot read the image (corrupt or not an image)");

  flight.frames = {flight.frames[0]};
  // Metadata: EXIF/XMP, then the flight's defaults, then the frame's row; what is ignored goes.
  const FrameInput exif = FlightFrame(flight, 0);
  REQUIRE(exif.meta.rel_alt_m);
  REQUIRE(exif.meta.yaw_deg);
  flight.defaults.rel_alt_m = 50;
  flight.defaults.prior_lat = 46.8427;
  flight.defaults.prior_lon = -91.9938;
  flight.defaults.prior_radius_m = 200;
  flight.metas["DJI_0031.JPG"].rel_alt_m = 41;
  flight.use_heading = false;
  const FrameInput merged = FlightFrame(flight, 0);
  CHECK(merged.name == "DJI_0031.JPG");
  CHECK(*merged.meta.rel_alt_m == 41);
  CHECK(*merged.meta.prior_radius_m == 200);
  CHECK_FALSE(merged.meta.yaw_deg);
  CHECK(merged.camera.has_value());
  // One file alone is the same as a flight of one.
  const FrameResult alone = LocalizeFile(b.localizer, flight.frames[0], flight.camera);
  CHECK(alone.fix.lat == results[0].fix.lat);
  CHECK(alone.fix.lon == results[0].fix.lon);
}

}  // namespace
}  // namespace glvl
