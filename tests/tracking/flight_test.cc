#include "libglvl/tracking/flight.h"

#include <atomic>
#include <filesystem>
#include <memory>
#include <fstream>
#include <vector>

#include "libglvl/localization/presets.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

// A valid PNG (checksums right, one IDAT, IEND) whose header claims 100000 x 100000 RGB pixels:
// OpenCV's imread throws for it (more than CV_IO_MAX_IMAGE_PIXELS) rather than returning empty.
void WriteHugePng(const std::string& path) {
  const unsigned char bytes[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44,
      0x52, 0x00, 0x01, 0x86, 0xa0, 0x00, 0x01, 0x86, 0xa0, 0x08, 0x02, 0x00, 0x00, 0x00, 0x27,
      0x30, 0x9c, 0x9f, 0x00, 0x00, 0x00, 0x11, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60,
      0x18, 0x05, 0xa3, 0x60, 0x14, 0x0c, 0x77, 0x00, 0x00, 0x03, 0xe8, 0x00, 0x01, 0xb3, 0xa6,
      0xd3, 0x46, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes), sizeof(bytes));
}

// SIFT that throws once armed: the index builds, then every frame's detection fails, as a bug
// or an out-of-memory inside the pipeline would.
std::atomic<bool> armed{false};
class ArmedDetector : public Detector {
 public:
  explicit ArmedDetector(Config& block) {
    Config sift = Config::Parse("name: sift\n");
    inner_ = DetectorRegistry().Create(sift);
    block.Accept("name");
  }
  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    if (armed) throw cv::Exception(cv::Error::StsNoMem, "out of memory", "Detect", "", 0);
    return inner_->Detect(image, mask);
  }
  DescriptorNorm Norm() const override { return inner_->Norm(); }
  std::string Name() const override { return "armed"; }

 private:
  std::unique_ptr<Detector> inner_;
};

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
  WriteHugePng(flight.frames[1]);
  std::ofstream(flight.frames[2]) << "garbage";
  flight.camera = Camera::Load(test::SourcePath("data/brighton/camera.yaml"));
  flight.tracking.enabled = false;  // cold: each frame on its own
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
  CHECK(results[1].fix.reason ==
        "cannot read the image: OpenCV refuses it (pixels <= CV_IO_MAX_IMAGE_PIXELS; its limits: "
        "2^30 pixels, 2^20 a side)");
  CHECK(results[2].fix.reason == "cannot read the image (corrupt or not an image)");
  CHECK(results[0].source == FixSource::kMap);
  CHECK(results[0].map_fix.lat == results[0].fix.lat);
  CHECK(results[0].map_status.empty());

  // Tracked, the unreadable frames are the track's guesses, with the reason they were not
  // searched; the track started on the first frame.
  flight.tracking.enabled = true;
  const std::vector<FrameResult> tracked = LocalizeFlight(b.localizer, flight);
  REQUIRE(tracked.size() == 4);
  CHECK(tracked[0].map_status == "track started");
  CHECK(tracked[0].fix.lat == results[0].fix.lat);
  CHECK(tracked[0].fix.lon == Approx(results[0].fix.lon).margin(1e-12));
  CHECK(tracked[0].fix.sigma_m == Approx(results[0].fix.sigma_m));
  for (int i : {1, 2}) {
    CHECK(tracked[i].source == FixSource::kPredicted);
    CHECK(tracked[i].fix.success);
    CHECK_FALSE(tracked[i].map_searched);
    CHECK(tracked[i].map_status == results[i].fix.reason);
    CHECK(tracked[i].fix.sigma_m > tracked[0].fix.sigma_m);
  }
  // The motion resumes across them: DJI_0032 matched against DJI_0031, chained onto its fix,
  // lands where DJI_0032's own map fix is.
  CHECK(tracked[3].source == FixSource::kOdometry);
  const double apart = GeodesicDistance({tracked[3].fix.lat, tracked[3].fix.lon},
                                        {results[3].fix.lat, results[3].fix.lon});
  INFO("odometry vs map fix: " << apart << " m, sigma " << tracked[3].fix.sigma_m << " m");
  CHECK(apart < tracked[3].fix.sigma_m);
  CHECK(apart > 0);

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

TEST_CASE("LocalizeFlight: an exception inside the pipeline costs that frame only",
          "[localization]") {
  Brighton b;
  DetectorRegistry().Register("armed", "SIFT that throws once armed (test)",
                              [](Config& block) { return std::make_unique<ArmedDetector>(block); });
  struct Unregister {  // other tests list the registered detectors
    ~Unregister() { DetectorRegistry().Unregister("armed"); }
  } unregister;
  const Localizer localizer(
      b.localizer.map(), ResolveConfig(Config::Parse("preset: sift\ndetector: {name: armed}\n")));
  Flight flight;
  flight.frames = {b.Frame("DJI_0031.JPG"), b.Frame("DJI_0032.JPG")};
  armed = true;
  const std::vector<FrameResult> results = LocalizeFlight(localizer, flight);
  armed = false;
  REQUIRE(results.size() == 2);
  for (const FrameResult& result : results) {
    CHECK_FALSE(result.fix.success);
    CHECK(result.fix.reason ==
          "error while localizing this frame: out of memory (OpenCV, in Detect)");
  }
}

}  // namespace
}  // namespace glvl
