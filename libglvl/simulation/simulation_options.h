// Options of the flight simulator, composed as SimulationOptions{camera, flight, imaging, change,
// map_degradation, meta, seed}, and its named presets.
//
// Every struct has defaults for a realistic survey flight over a turku-like map (1024 x 768
// frames, 70 deg horizontal field of view, 100-150 m above ground, nearly nadir, heading along the
// track), IsValid() with a message naming the field, and FromConfig() reading every field from a
// config block (absent keys keep their defaults and are written back, so the block ends up as the
// fully resolved configuration that the simulator saves as config.yaml).
//
// Random amounts ("drawn per frame") come from a cv::RNG seeded with the seed and the frame index,
// so a frame does not depend on how many frames are rendered after it.
#pragma once

#include <string>
#include <vector>

#include "libglvl/camera/camera.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

struct CameraOptions {
  // Frame size, pixels.
  int width = 1024;
  int height = 768;
  // Horizontal field of view, degrees, in (0, 180); gives fx when fx is 0.
  double hfov_deg = 70;
  // Focal lengths, pixels; 0: fx from hfov_deg, fy = fx.
  double fx = 0;
  double fy = 0;
  // Principal point, pixels (glvl convention: (0, 0) is the centre of the top-left pixel);
  // negative: the image centre, (width - 1) / 2 and (height - 1) / 2.
  double cx = -1;
  double cy = -1;
  // Radial distortion, OpenCV's model as in Camera: x_d = x (1 + k1 r^2 + k2 r^4).
  double k1 = -0.02;
  double k2 = 0;

  bool IsValid(std::string* error) const;
  static CameraOptions FromConfig(Config& block);
  // The intrinsics these options describe (written to camera.yaml).
  Camera ToCamera() const;
};

// The path flown: kLawnmower ("lawnmower"): parallel lines over the area, flown back and forth;
// kRandomWalk ("random_walk"): a smooth random walk that stays over the area and steers around
// holes; kWaypoints ("waypoints"): the polyline through the points of FlightOptions::waypoints.
enum class PathKind { kLawnmower, kRandomWalk, kWaypoints };
inline constexpr EnumName<PathKind> kPathKindNames[] = {{PathKind::kLawnmower, "lawnmower"},
                                                        {PathKind::kRandomWalk, "random_walk"},
                                                        {PathKind::kWaypoints, "waypoints"}};
// The camera's heading: kTrack ("track"): the direction of flight; kFixed ("fixed"):
// FlightOptions::heading_deg; kRandom ("random"): uniform in [0, 360) for each frame.
enum class HeadingMode { kTrack, kFixed, kRandom };
inline constexpr EnumName<HeadingMode> kHeadingModeNames[] = {{HeadingMode::kTrack, "track"},
                                                              {HeadingMode::kFixed, "fixed"},
                                                              {HeadingMode::kRandom, "random"}};

struct FlightOptions {
  // Frames to render. A waypoints flight may end earlier, at its last waypoint.
  int frames = 50;
  // Height of the camera above the ground, metres; it wanders within [min, max].
  double altitude_min_m = 100;
  double altitude_max_m = 150;
  // Largest change of height between consecutive frames, metres.
  double altitude_step_m = 5;
  // Height of the (flat) ground above the WGS 84 ellipsoid, metres: cam_alt_m in truth.csv is
  // ground_altitude_m + rel_alt_m.
  double ground_altitude_m = 0;
  // The path (PathKind, above).
  PathKind path = PathKind::kLawnmower;
  // Waypoints CSV for path = kWaypoints: columns lat, lon (WGS 84 degrees) and optionally alt_m
  // (height above ground, metres, replacing the random altitude).
  std::string waypoints;
  // Area to fly over, [min_lat, min_lon, max_lat, max_lon] in WGS 84 degrees; empty: the map.
  std::vector<double> area;
  // Ground speed, m/s, and time between frames, s: frames are speed_mps * frame_interval_s apart.
  double speed_mps = 12;
  double frame_interval_s = 2;
  // Lawnmower: distance between lines, metres; 0: the footprint width at the mean altitude times
  // (1 - side_overlap).
  double line_spacing_m = 0;
  double side_overlap = 0.3;
  // Random walk: standard deviation of the change of turn rate from frame to frame, degrees.
  double turn_sigma_deg = 10;
  // Heading (HeadingMode, above).
  HeadingMode heading = HeadingMode::kTrack;
  // Heading for heading = kFixed, degrees clockwise from north.
  double heading_deg = 0;
  // Standard deviation of the noise added to track and fixed headings (crab angle in wind, yaw
  // control), degrees.
  double heading_jitter_deg = 3;
  // Largest angle between the optical axis and nadir, degrees: pitch (forward) and roll
  // (sideways) offsets are drawn uniformly in a disc of this radius.
  double max_tilt_deg = 5;
  // Poses tried at one path position (new altitude, tilt and heading; for the random walk a new
  // direction) before the position is skipped because every footprint left the map or touched
  // a hole.
  int max_pose_tries = 20;
  // Consecutive path positions skipped before the simulation gives up with an error.
  int max_skipped_positions = 200;
  // Gaps in the recording, to test tracking and re-localization (the drone flies on): from frame
  // blackout_start (-1: none), blackout_frames frames are recorded black (a covered lens, a
  // cloud) and keep their truth rows; and each frame is dropped (no image and no rows, its number
  // skipped) with probability drop_probability, in [0, 1).
  int blackout_start = -1;
  int blackout_frames = 0;
  double drop_probability = 0;

  bool IsValid(std::string* error) const;
  static FlightOptions FromConfig(Config& block);
  // Distance between consecutive frames along the path, metres.
  double FrameSpacing() const { return speed_mps * frame_interval_s; }
};

// Image formation after the perspective view: effects are applied in this order (scene, lens,
// sensor, encoding), each off at 0 (or at its neutral value), amounts drawn per frame.
struct ImagingOptions {
  // Soft cloud shadows: up to this many dark blobs per frame (count drawn in [0, shadows]).
  int shadows = 1;
  // Largest darkening at a shadow's core, in [0, 1) (0.4: 40% darker), drawn in [0, max].
  double shadow_strength = 0.3;
  // Haze: blend towards a pale sky colour by an amount drawn in [0, haze], in [0, 1).
  double haze = 0.05;
  // Defocus: Gaussian blur with sigma drawn in [0, defocus_sigma_px], pixels.
  double defocus_sigma_px = 0.7;
  // Motion blur: a line kernel of length drawn in [0, motion_blur_px] pixels, random direction.
  double motion_blur_px = 2;
  // Exposure error: a gain of 2^ev with ev drawn in [-exposure_ev, exposure_ev], stops.
  double exposure_ev = 0.3;
  // Vignetting: relative light loss at the frame corners, in [0, 1).
  double vignetting = 0.15;
  // White balance: red and blue gains each drawn in [1 - white_balance, 1 + white_balance].
  double white_balance = 0.05;
  // Sensor noise: Gaussian read noise (standard deviation in 8-bit levels) plus shot noise with
  // variance shot_noise * signal (signal in 8-bit levels).
  double noise_sigma = 1.5;
  double shot_noise = 0.2;
  // Tone curve: out = in^(1 / gamma), gamma drawn in [gamma - gamma_jitter, gamma + jitter].
  double gamma = 1.0;
  double gamma_jitter = 0.05;
  // Colour saturation factor (1: unchanged), drawn in [saturation - jitter, saturation + jitter].
  double saturation = 1.0;
  double saturation_jitter = 0.1;
  // JPEG quality of the frames, 1..100.
  int jpeg_quality = 90;

  bool IsValid(std::string* error) const;
  static ImagingOptions FromConfig(Config& block);
};

// Change of the scene since the map was made. Regions are placed on the ground (seeded per
// 100 m cell of the flight area), so overlapping frames show the same change.
struct ChangeOptions {
  // Changed regions per square kilometre: rectangles pasted with a new surface (roofs, parked
  // cars) or polygons recoloured (mown or ploughed fields, fresh gravel).
  double regions_per_km2 = 40;
  // Size (longer side) of a region, metres, drawn log-uniformly in [min, max].
  double region_min_m = 3;
  double region_max_m = 40;
  // Fraction of regions that are recoloured rather than pasted, in [0, 1].
  double recolour_fraction = 0.5;
  // Season-like colour shift of the whole scene, in [0, 1]: vegetation turns yellow-brown,
  // colours fade; the same for the whole flight.
  double season_shift = 0.15;

  bool IsValid(std::string* error) const;
  static ChangeOptions FromConfig(Config& block);
};

// The map the localizer gets, made worse independently of the frames (frames are always
// rendered from the original map). Active when any field differs from its neutral value; the
// simulator then writes map.tif.
struct MapDegradationOptions {
  // Ground resolution of the degraded map, metres per pixel (1.0 from a 0.135 m/px source);
  // 0: keep the source's. Never finer than the source.
  double resolution_m = 0;
  // Gaussian blur at the degraded map's resolution, sigma in pixels.
  double blur_sigma_px = 0;
  // Colour grade: out = ((in * contrast + brightness) per-channel gains) then ^(1/gamma), then
  // saturation; brightness in 8-bit levels.
  double brightness = 0;
  double contrast = 1;
  double gamma = 1;
  double saturation = 1;
  double red_gain = 1;
  double blue_gain = 1;

  bool IsValid(std::string* error) const;
  static MapDegradationOptions FromConfig(Config& block);
  bool IsActive() const;
};

// What the flight controller reports per frame in meta.csv (never the GNSS position).
struct MetaOptions {
  // Write yaw_deg (the compass heading of the camera).
  bool heading = false;
  // Write pitch_deg and roll_deg (from the IMU and gimbal).
  bool attitude = false;
  // Standard deviation of the error of the reported rel_alt_m (barometer), metres.
  double altitude_noise_m = 0;
  // Standard deviation of the error of the reported heading (compass), degrees.
  double heading_noise_deg = 0;

  bool IsValid(std::string* error) const;
  static MetaOptions FromConfig(Config& block);
};

struct SimulationOptions {
  CameraOptions camera;
  FlightOptions flight;
  ImagingOptions imaging;
  ChangeOptions change;
  MapDegradationOptions map_degradation;
  MetaOptions meta;
  // Seed of every random choice: the same map, options and seed give the same bytes.
  int seed = 0;

  bool IsValid(std::string* error) const;
  // Reads `seed` and the blocks camera, flight, imaging, change, map_degradation and meta;
  // unknown keys are errors. Throws std::invalid_argument naming the key (or IsValid()'s message).
  static SimulationOptions FromConfig(Config& config);
  // The options as a config (the same keys FromConfig reads), for config.yaml.
  Config ToConfig() const;
};

// The field lists (libglvl/util/options.h): each struct's block, and the whole config for
// SimulationOptions (`seed` and the blocks).
void Bind(Config& block, CameraOptions* o);
void Bind(Config& block, FlightOptions* o);
void Bind(Config& block, ImagingOptions* o);
void Bind(Config& block, ChangeOptions* o);
void Bind(Config& block, MapDegradationOptions* o);
void Bind(Config& block, MetaOptions* o);
void Bind(Config& config, SimulationOptions* o);

// Names of the presets, for --help: "clean", "realistic", "hard".
std::vector<std::string> SimulationPresetNames();

// A preset as a config to read with SimulationOptions::FromConfig(), after merging a user's file
// over it:
//   clean      no photometric effect, no change, no tilt, no lens distortion, JPEG quality 95;
//   realistic  the defaults: mild effects of a survey camera, some change since the map;
//   hard       strong photometric change (exposure, haze, shadows, season, white balance, noise,
//              blur), many changed regions, tilt up to 15 deg, random heading, JPEG quality 75.
// Throws std::invalid_argument for an unknown name, listing the known ones.
Config SimulationPreset(const std::string& name);

}  // namespace glvl
