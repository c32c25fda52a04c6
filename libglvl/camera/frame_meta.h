// FrameMeta: what a flight controller knows about a frame without satellite navigation.
#pragma once

#include <map>
#include <optional>
#include <string>

namespace glvl {

// Every field is optional: the localizer uses what is there and searches over the rest.
struct FrameMeta {
  std::optional<double> rel_alt_m;   // height above the ground, metres (barometer / take-off)
  std::optional<double> yaw_deg;     // camera heading: image up, clockwise from north, degrees
  std::optional<double> pitch_deg;   // camera pitch, -90 = looking straight down (nadir)
  std::optional<double> roll_deg;    // camera roll, degrees
  std::optional<double> focal_35mm;  // EXIF FocalLengthIn35mmFilm (used without a camera file)
  // A position prior (an INS, the last GNSS fix before jamming): WGS 84 degrees of the frame
  // centre's ground point, and the radius in metres it certainly lies within. The localizer then
  // matches only patches that reach into that circle. Set all three or none.
  std::optional<double> prior_lat, prior_lon, prior_radius_m;

  // True when the three prior fields are set and usable: |lat| <= 90, |lon| <= 180, radius > 0.
  bool HasValidPrior() const;

  // Fields of `other` that are set replace those of this one.
  void Update(const FrameMeta& other);
  // "rel_alt_m=39.8 yaw_deg=45" for logs, "none" when empty.
  std::string ToString() const;
};

// Reads what an image file carries, through GDAL's EXIF and XMP metadata: EXIF
// FocalLengthIn35mmFilm and, for DJI photos, the XMP tags drone-dji:RelativeAltitude,
// GimbalYawDegree, GimbalPitchDegree and GimbalRollDegree. GPS tags are never read. Returns an
// empty FrameMeta for an image without such tags; throws std::runtime_error when the file
// cannot be opened.
FrameMeta ReadImageMeta(const std::string& image_path);

// Per-frame metadata from a CSV with a `frame` column and any of rel_alt_m, yaw_deg,
// pitch_deg, roll_deg and the prior prior_lat, prior_lon, prior_sigma_m (1-sigma metres; the
// search radius is kPriorSigmas times it). Empty cells are unset. Keys are frame file names as
// written.
// Throws std::invalid_argument naming file, line and column for a bad value, or when there is no
// `frame` column.
std::map<std::string, FrameMeta> ReadFrameMetaCsv(const std::string& csv_path);
// A prior_sigma_m of the meta CSV becomes a search radius of this many sigmas (3: the true
// position lies outside it with 1% probability for a 2-D Gaussian error).
constexpr double kPriorSigmas = 3;
// The search radius of a prior given without one (glvl-localize --prior LAT,LON).
constexpr double kDefaultPriorRadiusM = 1000;

}  // namespace glvl
