#include "libglvl/simulation/simulation_options.h"

#include <cmath>

#include "libglvl/simulation/camera_pose.h"
#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {

// Each Bind() lists the fields of one struct once (libglvl/util/options.h).
void Bind(Config& block, CameraOptions* o) {
  block.Read("width", &o->width);
  block.Read("height", &o->height);
  block.Read("hfov_deg", &o->hfov_deg);
  block.Read("fx", &o->fx);
  block.Read("fy", &o->fy);
  block.Read("cx", &o->cx);
  block.Read("cy", &o->cy);
  block.Read("k1", &o->k1);
  block.Read("k2", &o->k2);
}

void Bind(Config& block, FlightOptions* o) {
  block.Read("frames", &o->frames);
  block.Read("altitude_min_m", &o->altitude_min_m);
  block.Read("altitude_max_m", &o->altitude_max_m);
  block.Read("altitude_step_m", &o->altitude_step_m);
  block.Read("ground_altitude_m", &o->ground_altitude_m);
  ReadEnum(block, "path", &o->path, kPathKindNames);
  block.Read("waypoints", &o->waypoints);
  block.Read("area", &o->area);
  block.Read("speed_mps", &o->speed_mps);
  block.Read("frame_interval_s", &o->frame_interval_s);
  block.Read("line_spacing_m", &o->line_spacing_m);
  block.Read("side_overlap", &o->side_overlap);
  block.Read("turn_sigma_deg", &o->turn_sigma_deg);
  ReadEnum(block, "heading", &o->heading, kHeadingModeNames);
  block.Read("heading_deg", &o->heading_deg);
  block.Read("heading_jitter_deg", &o->heading_jitter_deg);
  block.Read("max_tilt_deg", &o->max_tilt_deg);
  block.Read("max_pose_tries", &o->max_pose_tries);
  block.Read("max_skipped_positions", &o->max_skipped_positions);
  block.Read("blackout_start", &o->blackout_start);
  block.Read("blackout_frames", &o->blackout_frames);
  block.Read("drop_probability", &o->drop_probability);
}

void Bind(Config& block, ImagingOptions* o) {
  block.Read("shadows", &o->shadows);
  block.Read("shadow_strength", &o->shadow_strength);
  block.Read("haze", &o->haze);
  block.Read("defocus_sigma_px", &o->defocus_sigma_px);
  block.Read("motion_blur_px", &o->motion_blur_px);
  block.Read("exposure_ev", &o->exposure_ev);
  block.Read("vignetting", &o->vignetting);
  block.Read("white_balance", &o->white_balance);
  block.Read("noise_sigma", &o->noise_sigma);
  block.Read("shot_noise", &o->shot_noise);
  block.Read("gamma", &o->gamma);
  block.Read("gamma_jitter", &o->gamma_jitter);
  block.Read("saturation", &o->saturation);
  block.Read("saturation_jitter", &o->saturation_jitter);
  block.Read("jpeg_quality", &o->jpeg_quality);
}

void Bind(Config& block, ChangeOptions* o) {
  block.Read("regions_per_km2", &o->regions_per_km2);
  block.Read("region_min_m", &o->region_min_m);
  block.Read("region_max_m", &o->region_max_m);
  block.Read("recolour_fraction", &o->recolour_fraction);
  block.Read("season_shift", &o->season_shift);
}

void Bind(Config& block, MapDegradationOptions* o) {
  block.Read("resolution_m", &o->resolution_m);
  block.Read("blur_sigma_px", &o->blur_sigma_px);
  block.Read("brightness", &o->brightness);
  block.Read("contrast", &o->contrast);
  block.Read("gamma", &o->gamma);
  block.Read("saturation", &o->saturation);
  block.Read("red_gain", &o->red_gain);
  block.Read("blue_gain", &o->blue_gain);
}

void Bind(Config& block, MetaOptions* o) {
  block.Read("heading", &o->heading);
  block.Read("attitude", &o->attitude);
  block.Read("altitude_noise_m", &o->altitude_noise_m);
  block.Read("heading_noise_deg", &o->heading_noise_deg);
}

void Bind(Config& config, SimulationOptions* o) {
  config.Read("seed", &o->seed);
  BindBlock(config, "camera", &o->camera);
  BindBlock(config, "flight", &o->flight);
  BindBlock(config, "imaging", &o->imaging);
  BindBlock(config, "change", &o->change);
  BindBlock(config, "map_degradation", &o->map_degradation);
  BindBlock(config, "meta", &o->meta);
}

namespace {

bool InRange(double value, double low, double high) { return value >= low && value <= high; }

}  // namespace

bool CameraOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(width >= 16 && width <= 16384, "CameraOptions.width", width, "in [16, 16384]");
  GLVL_REQUIRE(height >= 16 && height <= 16384, "CameraOptions.height", height, "in [16, 16384]");
  if (fx == 0) {
    GLVL_REQUIRE(hfov_deg > 0 && hfov_deg < 180, "CameraOptions.hfov_deg", hfov_deg,
                 "in (0, 180) degrees");
  }
  GLVL_REQUIRE(fx >= 0 && std::isfinite(fx), "CameraOptions.fx", fx, ">= 0 (0: from hfov_deg)");
  GLVL_REQUIRE(fy >= 0 && std::isfinite(fy), "CameraOptions.fy", fy, ">= 0 (0: equal to fx)");
  GLVL_REQUIRE(std::isfinite(k1) && std::abs(k1) <= 2, "CameraOptions.k1", k1, "in [-2, 2]");
  GLVL_REQUIRE(std::isfinite(k2) && std::abs(k2) <= 2, "CameraOptions.k2", k2, "in [-2, 2]");
  const Camera camera = ToCamera();
  std::string camera_error;
  if (!camera.IsValid(&camera_error)) {
    *error = "CameraOptions: " + camera_error;
    return false;
  }
  if (!DistortionIsMonotonic(camera)) {
    *error = GLVL_MESSAGE("CameraOptions.k1 = " << k1 << ", k2 = " << k2
                                                << ": the lens distortion folds over inside the "
                                                << width << " x " << height
                                                << " frame (not invertible); use smaller values");
    return false;
  }
  return true;
}

CameraOptions CameraOptions::FromConfig(Config& block) { return ReadOptions<CameraOptions>(block); }

Camera CameraOptions::ToCamera() const {
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = fx > 0 ? fx : (width / 2.0) / std::tan(hfov_deg * CV_PI / 360.0);
  camera.fy = fy > 0 ? fy : camera.fx;
  camera.cx = cx < 0 ? (width - 1) / 2.0 : cx;
  camera.cy = cy < 0 ? (height - 1) / 2.0 : cy;
  camera.k1 = k1;
  camera.k2 = k2;
  return camera;
}

bool FlightOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(frames >= 0, "FlightOptions.frames", frames, ">= 0");
  GLVL_REQUIRE(altitude_min_m > 0, "FlightOptions.altitude_min_m", altitude_min_m, "> 0");
  GLVL_REQUIRE(altitude_max_m >= altitude_min_m && std::isfinite(altitude_max_m),
               "FlightOptions.altitude_max_m", altitude_max_m,
               ">= altitude_min_m (" << altitude_min_m << ")");
  GLVL_REQUIRE(altitude_step_m >= 0, "FlightOptions.altitude_step_m", altitude_step_m, ">= 0");
  GLVL_REQUIRE(std::isfinite(ground_altitude_m), "FlightOptions.ground_altitude_m",
               ground_altitude_m, "finite");
  GLVL_REQUIRE(path != PathKind::kWaypoints || !waypoints.empty(), "FlightOptions.waypoints", "''",
               "a CSV file (columns lat, lon, optional alt_m) when path = waypoints");
  if (!area.empty()) {
    GLVL_REQUIRE(area.size() == 4, "FlightOptions.area", "a list of " << area.size() << " numbers",
                 "[min_lat, min_lon, max_lat, max_lon] or empty");
    GLVL_REQUIRE(InRange(area[0], -90, 90) && InRange(area[2], -90, 90) && area[0] < area[2] &&
                     InRange(area[1], -180, 180) && InRange(area[3], -180, 180) &&
                     area[1] < area[3],
                 "FlightOptions.area",
                 "[" << area[0] << ", " << area[1] << ", " << area[2] << ", " << area[3] << "]",
                 "[min_lat, min_lon, max_lat, max_lon] with min < max, in WGS 84 degrees");
  }
  GLVL_REQUIRE(blackout_start >= -1, "FlightOptions.blackout_start", blackout_start,
               ">= -1 (-1: no blackout)");
  GLVL_REQUIRE(blackout_frames >= 0, "FlightOptions.blackout_frames", blackout_frames, ">= 0");
  GLVL_REQUIRE(drop_probability >= 0 && drop_probability < 1, "FlightOptions.drop_probability",
               drop_probability, "in [0, 1)");
  GLVL_REQUIRE(speed_mps > 0, "FlightOptions.speed_mps", speed_mps, "> 0");
  GLVL_REQUIRE(frame_interval_s > 0, "FlightOptions.frame_interval_s", frame_interval_s, "> 0");
  GLVL_REQUIRE(line_spacing_m >= 0, "FlightOptions.line_spacing_m", line_spacing_m,
               ">= 0 (0: from the footprint and side_overlap)");
  GLVL_REQUIRE(side_overlap >= 0 && side_overlap < 1, "FlightOptions.side_overlap", side_overlap,
               "in [0, 1)");
  GLVL_REQUIRE(InRange(turn_sigma_deg, 0, 180), "FlightOptions.turn_sigma_deg", turn_sigma_deg,
               "in [0, 180]");
  GLVL_REQUIRE(std::isfinite(heading_deg), "FlightOptions.heading_deg", heading_deg, "finite");
  GLVL_REQUIRE(InRange(heading_jitter_deg, 0, 180), "FlightOptions.heading_jitter_deg",
               heading_jitter_deg, "in [0, 180]");
  GLVL_REQUIRE(InRange(max_tilt_deg, 0, 60), "FlightOptions.max_tilt_deg", max_tilt_deg,
               "in [0, 60] degrees");
  GLVL_REQUIRE(max_pose_tries >= 1, "FlightOptions.max_pose_tries", max_pose_tries, ">= 1");
  GLVL_REQUIRE(max_skipped_positions >= 0, "FlightOptions.max_skipped_positions",
               max_skipped_positions, ">= 0");
  return true;
}

FlightOptions FlightOptions::FromConfig(Config& block) { return ReadOptions<FlightOptions>(block); }

bool ImagingOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(shadows >= 0 && shadows <= 20, "ImagingOptions.shadows", shadows, "in [0, 20]");
  GLVL_REQUIRE(shadow_strength >= 0 && shadow_strength < 1, "ImagingOptions.shadow_strength",
               shadow_strength, "in [0, 1)");
  GLVL_REQUIRE(haze >= 0 && haze < 1, "ImagingOptions.haze", haze, "in [0, 1)");
  GLVL_REQUIRE(InRange(defocus_sigma_px, 0, 50), "ImagingOptions.defocus_sigma_px",
               defocus_sigma_px, "in [0, 50] pixels");
  GLVL_REQUIRE(InRange(motion_blur_px, 0, 200), "ImagingOptions.motion_blur_px", motion_blur_px,
               "in [0, 200] pixels");
  GLVL_REQUIRE(InRange(exposure_ev, 0, 5), "ImagingOptions.exposure_ev", exposure_ev,
               "in [0, 5] stops");
  GLVL_REQUIRE(vignetting >= 0 && vignetting < 1, "ImagingOptions.vignetting", vignetting,
               "in [0, 1)");
  GLVL_REQUIRE(white_balance >= 0 && white_balance < 1, "ImagingOptions.white_balance",
               white_balance, "in [0, 1)");
  GLVL_REQUIRE(InRange(noise_sigma, 0, 100), "ImagingOptions.noise_sigma", noise_sigma,
               "in [0, 100] levels");
  GLVL_REQUIRE(InRange(shot_noise, 0, 100), "ImagingOptions.shot_noise", shot_noise, "in [0, 100]");
  GLVL_REQUIRE(gamma > 0 && gamma <= 10, "ImagingOptions.gamma", gamma, "in (0, 10]");
  GLVL_REQUIRE(gamma_jitter >= 0 && gamma_jitter < gamma, "ImagingOptions.gamma_jitter",
               gamma_jitter, ">= 0 and < gamma (" << gamma << ")");
  GLVL_REQUIRE(InRange(saturation, 0, 10), "ImagingOptions.saturation", saturation, "in [0, 10]");
  GLVL_REQUIRE(saturation_jitter >= 0 && saturation_jitter <= saturation,
               "ImagingOptions.saturation_jitter", saturation_jitter,
               ">= 0 and <= saturation (" << saturation << ")");
  GLVL_REQUIRE(jpeg_quality >= 1 && jpeg_quality <= 100, "ImagingOptions.jpeg_quality",
               jpeg_quality, "in [1, 100]");
  return true;
}

ImagingOptions ImagingOptions::FromConfig(Config& block) {
  return ReadOptions<ImagingOptions>(block);
}

bool ChangeOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(InRange(regions_per_km2, 0, 1e5), "ChangeOptions.regions_per_km2", regions_per_km2,
               "in [0, 100000]");
  GLVL_REQUIRE(region_min_m > 0, "ChangeOptions.region_min_m", region_min_m, "> 0");
  GLVL_REQUIRE(region_max_m >= region_min_m && region_max_m <= 100, "ChangeOptions.region_max_m",
               region_max_m, ">= region_min_m (" << region_min_m << ") and <= 100 m");
  GLVL_REQUIRE(InRange(recolour_fraction, 0, 1), "ChangeOptions.recolour_fraction",
               recolour_fraction, "in [0, 1]");
  GLVL_REQUIRE(InRange(season_shift, 0, 1), "ChangeOptions.season_shift", season_shift,
               "in [0, 1]");
  return true;
}

ChangeOptions ChangeOptions::FromConfig(Config& block) { return ReadOptions<ChangeOptions>(block); }

bool MapDegradationOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(resolution_m >= 0 && std::isfinite(resolution_m),
               "MapDegradationOptions.resolution_m", resolution_m, ">= 0 (0: keep the source's)");
  GLVL_REQUIRE(InRange(blur_sigma_px, 0, 50), "MapDegradationOptions.blur_sigma_px", blur_sigma_px,
               "in [0, 50] pixels");
  GLVL_REQUIRE(InRange(brightness, -255, 255), "MapDegradationOptions.brightness", brightness,
               "in [-255, 255] levels");
  GLVL_REQUIRE(contrast > 0 && contrast <= 10, "MapDegradationOptions.contrast", contrast,
               "in (0, 10]");
  GLVL_REQUIRE(gamma > 0 && gamma <= 10, "MapDegradationOptions.gamma", gamma, "in (0, 10]");
  GLVL_REQUIRE(InRange(saturation, 0, 10), "MapDegradationOptions.saturation", saturation,
               "in [0, 10]");
  GLVL_REQUIRE(red_gain > 0 && red_gain <= 10, "MapDegradationOptions.red_gain", red_gain,
               "in (0, 10]");
  GLVL_REQUIRE(blue_gain > 0 && blue_gain <= 10, "MapDegradationOptions.blue_gain", blue_gain,
               "in (0, 10]");
  return true;
}

MapDegradationOptions MapDegradationOptions::FromConfig(Config& block) {
  return ReadOptions<MapDegradationOptions>(block);
}

bool MapDegradationOptions::IsActive() const {
  return resolution_m > 0 || blur_sigma_px > 0 || brightness != 0 || contrast != 1 || gamma != 1 ||
         saturation != 1 || red_gain != 1 || blue_gain != 1;
}

bool MetaOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(InRange(altitude_noise_m, 0, 1000), "MetaOptions.altitude_noise_m", altitude_noise_m,
               "in [0, 1000] m");
  GLVL_REQUIRE(InRange(heading_noise_deg, 0, 180), "MetaOptions.heading_noise_deg",
               heading_noise_deg, "in [0, 180] degrees");
  return true;
}

MetaOptions MetaOptions::FromConfig(Config& block) { return ReadOptions<MetaOptions>(block); }

bool SimulationOptions::IsValid(std::string* error) const {
  return camera.IsValid(error) && flight.IsValid(error) && imaging.IsValid(error) &&
         change.IsValid(error) && map_degradation.IsValid(error) && meta.IsValid(error);
}

SimulationOptions SimulationOptions::FromConfig(Config& config) {
  return ReadOptions<SimulationOptions>(config);
}

Config SimulationOptions::ToConfig() const { return WriteOptions(*this); }

std::vector<std::string> SimulationPresetNames() { return {"clean", "realistic", "hard"}; }

Config SimulationPreset(const std::string& name) {
  if (name == "realistic") return Config::Parse("{}", "preset 'realistic'");
  if (name == "clean") {
    return Config::Parse(
        "camera: {k1: 0, k2: 0}\n"
        "flight: {max_tilt_deg: 0, heading_jitter_deg: 0}\n"
        "imaging: {shadows: 0, haze: 0, defocus_sigma_px: 0, motion_blur_px: 0, exposure_ev: 0,\n"
        "          vignetting: 0, white_balance: 0, noise_sigma: 0, shot_noise: 0, gamma: 1,\n"
        "          gamma_jitter: 0, saturation: 1, saturation_jitter: 0, jpeg_quality: 95}\n"
        "change: {regions_per_km2: 0, season_shift: 0}\n",
        "preset 'clean'");
  }
  if (name == "hard") {
    return Config::Parse(
        "camera: {k1: -0.05, k2: 0.01}\n"
        "flight: {max_tilt_deg: 15, heading: random}\n"
        "imaging: {shadows: 4, shadow_strength: 0.5, haze: 0.25, defocus_sigma_px: 1.5,\n"
        "          motion_blur_px: 5, exposure_ev: 0.8, vignetting: 0.3, white_balance: 0.15,\n"
        "          noise_sigma: 4, shot_noise: 0.6, gamma: 1, gamma_jitter: 0.2,\n"
        "          saturation: 0.9, saturation_jitter: 0.3, jpeg_quality: 75}\n"
        "change: {regions_per_km2: 200, region_max_m: 60, season_shift: 0.6}\n",
        "preset 'hard'");
  }
  GLVL_THROW_ARG("unknown simulation preset '" << name
                                               << "'; known: " << Join(SimulationPresetNames()));
}

}  // namespace glvl
