// Localizing frames from files, as glvl-localize run and glvl.Localizer.localize_many do.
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

namespace glvl {

// The image files (.jpg, .jpeg, .png, .tif, .tiff, .bmp, any case) directly in `folder`, sorted
// by name. Throws std::runtime_error when it is not a folder, std::invalid_argument when it has no
// images.
std::vector<std::string> ListFrames(const std::string& folder);

// One frame file: read in colour (a file that does not decode gives a fix with success = false
// and a reason, not an exception), its EXIF/XMP metadata (none when it has none) updated by
// `meta` when given, then localized.
FrameResult LocalizeFile(const Localizer& localizer, const std::string& path,
                         const std::optional<Camera>& camera, const FrameMeta* meta = nullptr);

// Scores `results` against `truth` (when not empty) and writes a run's outputs in `folder`:
// fixes.csv, track.geojson, track.png and, with truth, summary.json. Returns the summary.
Summary WriteRunOutputs(const std::string& folder, const Localizer& localizer,
                        const std::map<std::string, LatLon>& truth,
                        std::vector<FrameResult>* results);

}  // namespace glvl
