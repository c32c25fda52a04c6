#include "libglvl/tracking/flight.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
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

cv::Mat ReadFrameImage(const std::string& path, std::string* reason) {
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {  // OpenCV refuses some files by throwing (an absurd size)
    *reason = "cannot read the image: OpenCV refuses it (" + Trim(e.err) +
              "; its limits: 2^30 pixels, 2^20 a side)";
    return {};
  }
  if (image.empty()) *reason = "cannot read the image (corrupt or not an image)";
  return image;
}

FrameInput FlightFrame(const Flight& flight, std::size_t i) {
  const std::string& path = flight.frames.at(i);
  FrameInput input;
  input.name = fs::path(path).filename().string();
  input.camera = flight.camera;
  try {
    input.meta = ReadImageMeta(path);
  } catch (const std::exception&) {
    // A format GDAL cannot open for metadata: localize without it.
  }
  input.meta.Update(flight.defaults);
  const auto row = flight.metas.find(input.name);
  if (row != flight.metas.end()) input.meta.Update(row->second);
  if (!flight.use_altitude) input.meta.rel_alt_m.reset();
  if (!flight.use_heading) input.meta.yaw_deg.reset();
  return input;
}

std::vector<FrameResult> LocalizeFlight(const Localizer& localizer, const Flight& flight,
                                        const ProgressCallback& progress) {
  std::vector<FrameResult> results;
  std::unique_ptr<Tracker> tracker;
  if (flight.tracking.enabled) tracker = std::make_unique<Tracker>(localizer, flight.tracking);
  const std::size_t n = flight.frames.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (progress) progress(i, n);
    FrameResult result;
    const std::string frame = fs::path(flight.frames[i]).filename().string();
    std::string unreadable;
    const cv::Mat image = ReadFrameImage(flight.frames[i], &unreadable);
    // A failure inside the pipeline (a bug, memory) costs this frame only, with its first line.
    const auto failed = [&](const std::string& text) {
      result = FrameResult();
      result.fix.reason =
          "error while localizing this frame: " + Trim(text.substr(0, text.find('\n')));
    };
    try {
      if (tracker) {  // an unreadable frame still moves the track, by a guess
        result = tracker->Track(image, FlightFrame(flight, i));
      } else if (!image.empty()) {
        result.fix = localizer.Localize(image, FlightFrame(flight, i));
        result.source = result.fix.success ? FixSource::kMap : FixSource::kNone;
        result.map_searched = true;
        result.map_fix = result.fix;
      }
    } catch (const cv::Exception& e) {  // what() puts a multi-line message after a header
      failed(e.err + " (OpenCV, in " + e.func + ")");
    } catch (const std::exception& e) {
      failed(e.what());
    }
    if (image.empty()) {  // tracked: the track's guess, and why the frame was not searched
      result.map_fix.reason = unreadable;
      if (tracker) result.map_status = unreadable;
      if (!result.fix.success) result.fix.reason = unreadable;
    }
    result.frame = frame;
    results.push_back(std::move(result));
  }
  if (progress) progress(n, n);
  return results;
}

FrameResult LocalizeFile(const Localizer& localizer, const std::string& path,
                         const std::optional<Camera>& camera, const FrameMeta* meta) {
  Flight flight;
  flight.frames = {path};
  flight.camera = camera;
  if (meta != nullptr) flight.metas[fs::path(path).filename().string()] = *meta;
  flight.tracking.enabled = false;
  return LocalizeFlight(localizer, flight).front();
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
