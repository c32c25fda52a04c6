// Localizing frames from files: one flight runner (LocalizeFlight) that glvl-localize run,
// glvl.Localizer.localize_many and the benchmark all use, so that they give the same fixes. The
// frames of a flight are tracked (Tracker) unless its tracking options say otherwise.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/evaluation.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/tracking/tracker.h"
#include "libglvl/util/progress.h"

namespace glvl {

// The image files (.jpg, .jpeg, .png, .tif, .tiff, .bmp, any case) directly in `folder`, sorted
// by name. Throws std::runtime_error when it is not a folder, std::invalid_argument when it has no
// images.
std::vector<std::string> ListFrames(const std::string& folder);

// One frame file: read in colour (a file that does not decode gives a fix with success = false
// and a reason, not an exception), its EXIF/XMP metadata (none when it has none) updated by
// `meta` when given, then localized cold. A flight of one frame (LocalizeFlight).
FrameResult LocalizeFile(const Localizer& localizer, const std::string& path,
                         const std::optional<Camera>& camera, const FrameMeta* meta = nullptr);

// A flight, or a set of photos: its frame files in order and what is known about them.
struct Flight {
  std::vector<std::string> frames;  // image paths, localized in this order
  std::optional<Camera> camera;     // intrinsics (resized to each frame); none: EXIF or a search
  // Per frame, by file name: over the frame's own EXIF/XMP metadata (ReadFrameMetaCsv()).
  std::map<std::string, FrameMeta> metas;
  // Under every frame's `metas` row, over its EXIF/XMP: what holds for the whole flight
  // (glvl-localize --prior).
  FrameMeta defaults;
  // False: the altitude or the heading is ignored wherever it comes from (an untrusted compass;
  // the benchmark's no-heading rows).
  bool use_altitude = true;
  bool use_heading = true;
  // The frames are a flight in order and are tracked (TrackingOptions::enabled, the default);
  // disabled, each frame is localized cold, as an unordered set of photos.
  TrackingOptions tracking;
};

// The image of a frame file in colour; empty, with `*reason` set, when it cannot be read.
cv::Mat ReadFrameImage(const std::string& path, std::string* reason);
// Frame `i` of `flight` as the localizer gets it: its file name, the camera, and its metadata:
// EXIF/XMP, then `defaults`, then its `metas` row, less what use_altitude / use_heading drop.
FrameInput FlightFrame(const Flight& flight, std::size_t i);

// Localizes every frame of `flight` in order (ReadFrameImage, FlightFrame, then Tracker::Track,
// or Localize when tracking is disabled). `progress(done, total)` is called before each frame
// and once at the end. A frame that cannot be read or localized gives a FrameResult without a
// fix and its reason; never throws for a frame.
std::vector<FrameResult> LocalizeFlight(const Localizer& localizer, const Flight& flight,
                                        const ProgressCallback& progress = {});

// Scores `results` against `truth` (when not empty) and writes a run's outputs in `folder`:
// fixes.csv, track.geojson, track.png and, with truth, summary.json. Returns the summary.
Summary WriteRunOutputs(const std::string& folder, const Localizer& localizer,
                        const std::map<std::string, LatLon>& truth,
                        std::vector<FrameResult>* results);

}  // namespace glvl
