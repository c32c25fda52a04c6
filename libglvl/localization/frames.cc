#include "libglvl/localization/frames.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "libglvl/localization/outputs.h"
#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {

namespace fs = std::filesystem;

std::vector<std::string> ListFrames(const std::string& folder) {
  GLVL_CHECK_IO(fs::is_directory(folder), "frames folder '" << folder << "' is not a folder");
  std::vector<std::string> frames;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    for (const char* extension : {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp"}) {
      if (entry.is_regular_file() && EndsWithNoCase(name, extension)) {
        frames.push_back(entry.path().string());
        break;
      }
    }
  }
  std::sort(frames.begin(), frames.end());
  GLVL_CHECK_ARG(!frames.empty(),
                 "frames folder '" << folder << "' has no .jpg, .png or .tif images");
  return frames;
}

FrameResult LocalizeFile(const Localizer& localizer, const std::string& path,
                         const std::optional<Camera>& camera, const FrameMeta* meta) {
  FrameResult result;
  result.frame = fs::path(path).filename().string();
  FrameInput input;
  input.name = result.frame;
  input.camera = camera;
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) {
    result.fix.reason = "cannot read the image (corrupt or not an image)";
    return result;
  }
  try {
    input.meta = ReadImageMeta(path);
  } catch (const std::exception&) {
    // A format GDAL cannot open for metadata: localize without it.
  }
  if (meta != nullptr) input.meta.Update(*meta);
  result.fix = localizer.Localize(image, input);
  return result;
}

Summary WriteRunOutputs(const std::string& folder, const Localizer& localizer,
                        const std::map<std::string, LatLon>& truth,
                        std::vector<FrameResult>* results) {
  ScoreResults(truth, results);
  const fs::path out(folder);
  fs::create_directories(out);
  WriteFixesCsv((out / "fixes.csv").string(), *results, !truth.empty());
  WriteTrackGeoJson((out / "track.geojson").string(), *results);
  WriteTrackPlot((out / "track.png").string(), localizer.map(), *results, truth);
  const Summary summary = Summarize(*results, localizer.index().build_seconds());
  if (!truth.empty()) {
    std::ofstream file((out / "summary.json").string());
    file << summary.ToJson();
    GLVL_CHECK_IO(file.good(), "cannot write '" << (out / "summary.json").string() << "'");
  }
  return summary;
}

}  // namespace glvl
