// LocalizerOptions: reading and checking the localizer's option blocks.
#include <cmath>

#include "libglvl/localization/localizer.h"
#include "libglvl/util/check.h"

namespace glvl {

bool LocalizerOptions::IsValid(std::string* error) const {
  if (top_k < 0) {
    *error =
        GLVL_MESSAGE("LocalizerOptions.top_k = " << top_k << ", must be >= 0 (0: all patches)");
  } else if (early_exit_inliers < 0) {
    *error = GLVL_MESSAGE("LocalizerOptions.early_exit_inliers = " << early_exit_inliers
                                                                   << ", must be >= 0");
  } else if (!(scale_search_min_mpp > 0 && scale_search_max_mpp >= scale_search_min_mpp)) {
    *error = GLVL_MESSAGE("LocalizerOptions.scale_search_min_mpp = "
                          << scale_search_min_mpp << ", scale_search_max_mpp = "
                          << scale_search_max_mpp << ": need 0 < min <= max");
  } else if (!(scale_search_step > 1)) {
    *error = GLVL_MESSAGE("LocalizerOptions.scale_search_step = " << scale_search_step
                                                                  << ", must be > 1");
  } else if (!(scale_tolerance == 0 || scale_tolerance > 1)) {
    *error = GLVL_MESSAGE("LocalizerOptions.scale_tolerance = " << scale_tolerance
                                                                << ", must be 0 (off) or > 1");
  } else if (!(rotation_step_deg >= 0 && rotation_step_deg < 360 &&
               (rotation_step_deg == 0 ||
                std::abs(std::remainder(360.0, rotation_step_deg)) < 1e-9))) {
    *error = GLVL_MESSAGE("LocalizerOptions.rotation_step_deg = "
                          << rotation_step_deg << ", must be 0 (off) or divide 360");
  } else if (!(heading_tolerance_deg >= 0 && heading_tolerance_deg <= 180)) {
    *error = GLVL_MESSAGE("LocalizerOptions.heading_tolerance_deg = " << heading_tolerance_deg
                                                                      << ", must be in [0, 180]");
  } else if (!(max_anisotropy == 0 || max_anisotropy >= 1)) {
    *error = GLVL_MESSAGE("LocalizerOptions.max_anisotropy = " << max_anisotropy
                                                               << ", must be 0 (off) or >= 1");
  } else if (!(turn_tolerance_deg > 0 && turn_tolerance_deg <= 180)) {
    *error = GLVL_MESSAGE("LocalizerOptions.turn_tolerance_deg = " << turn_tolerance_deg
                                                                   << ", must be in (0, 180]");
  } else if (!(uncertainty_scale > 0 && uncertainty_floor_px >= 0)) {
    *error = GLVL_MESSAGE("LocalizerOptions.uncertainty_scale = "
                          << uncertainty_scale << ", uncertainty_floor_px = "
                          << uncertainty_floor_px << ": need scale > 0 and floor >= 0");
  } else if (!(frame_blur_px >= 0 && frame_blur_px <= 10)) {
    *error = GLVL_MESSAGE("LocalizerOptions.frame_blur_px = " << frame_blur_px
                                                              << ", must be in [0, 10]");
  } else if (screen_keep < 0) {
    *error = GLVL_MESSAGE("LocalizerOptions.screen_keep = " << screen_keep
                                                            << ", must be >= 0 (0: no screening)");
  } else if (screen_max_features < 0) {
    *error = GLVL_MESSAGE("LocalizerOptions.screen_max_features = " << screen_max_features
                                                                    << ", must be >= 0 (0: all)");
  } else if (!(screen_refine_turn_deg >= 0 && screen_refine_turn_deg <= 180)) {
    *error = GLVL_MESSAGE("LocalizerOptions.screen_refine_turn_deg = "
                          << screen_refine_turn_deg << ", must be in [0, 180] (0: never)");
  } else if (max_frame_size < 64) {
    *error =
        GLVL_MESSAGE("LocalizerOptions.max_frame_size = " << max_frame_size << ", must be >= 64");
  } else {
    return index.IsValid(error) && ransac.IsValid(error) && refinement.IsValid(error) &&
           integrity.IsValid(error);
  }
  return false;
}

LocalizerOptions LocalizerOptions::FromConfig(Config& config) {
  LocalizerOptions options;
  Config block = config.Block("localizer");
  block.Read("top_k", &options.top_k);
  block.Read("early_exit_inliers", &options.early_exit_inliers);
  block.Read("scale_search_min_mpp", &options.scale_search_min_mpp);
  block.Read("scale_search_max_mpp", &options.scale_search_max_mpp);
  block.Read("scale_search_step", &options.scale_search_step);
  block.Read("scale_tolerance", &options.scale_tolerance);
  block.Read("rotation_step_deg", &options.rotation_step_deg);
  block.Read("heading_tolerance_deg", &options.heading_tolerance_deg);
  block.Read("turn_tolerance_deg", &options.turn_tolerance_deg);
  block.Read("max_anisotropy", &options.max_anisotropy);
  block.Read("uncertainty_scale", &options.uncertainty_scale);
  block.Read("uncertainty_floor_px", &options.uncertainty_floor_px);
  block.Read("max_frame_size", &options.max_frame_size);
  block.Read("frame_blur_px", &options.frame_blur_px);
  block.CheckNoUnknownKeys();
  ThrowIfInvalid(options, block.Where());
  Config index = config.Block("index");
  options.index = IndexOptions::FromConfig(index);
  Config ransac = config.Block("ransac");
  options.ransac = RansacOptions::FromConfig(ransac);
  Config refinement = config.Block("refinement");
  options.refinement = RefinementOptions::FromConfig(refinement);
  options.integrity = IntegrityOptions::FromConfig(config);
  Config screen = config.Block("screen");
  screen.Read("keep", &options.screen_keep);
  screen.Read("max_features", &options.screen_max_features);
  screen.Read("refine_turn_deg", &options.screen_refine_turn_deg);
  screen.Accept("matcher");
  screen.CheckNoUnknownKeys();
  ThrowIfInvalid(options, screen.Where());
  return options;
}

}  // namespace glvl
