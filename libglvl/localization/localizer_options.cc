// LocalizerOptions: reading and checking the localizer's option blocks.
#include <cmath>

#include "libglvl/localization/localizer.h"
#include "libglvl/util/check.h"

namespace glvl {

bool LocalizerOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(top_k >= 0, "LocalizerOptions.top_k", top_k, ">= 0 (0: all patches)");
  GLVL_REQUIRE(early_exit_inliers >= 0, "LocalizerOptions.early_exit_inliers", early_exit_inliers,
               ">= 0");
  GLVL_REQUIRE(scale_search_min_mpp > 0, "LocalizerOptions.scale_search_min_mpp",
               scale_search_min_mpp, "> 0");
  GLVL_REQUIRE(scale_search_max_mpp >= scale_search_min_mpp,
               "LocalizerOptions.scale_search_max_mpp", scale_search_max_mpp,
               ">= scale_search_min_mpp (" << scale_search_min_mpp << ")");
  GLVL_REQUIRE(scale_search_step > 1, "LocalizerOptions.scale_search_step", scale_search_step,
               "> 1");
  GLVL_REQUIRE(scale_tolerance == 0 || scale_tolerance > 1, "LocalizerOptions.scale_tolerance",
               scale_tolerance, "0 (off) or > 1");
  GLVL_REQUIRE(rotation_step_deg >= 0 && rotation_step_deg < 360 &&
                   (rotation_step_deg == 0 ||
                    std::abs(std::remainder(360.0, rotation_step_deg)) < 1e-9),
               "LocalizerOptions.rotation_step_deg", rotation_step_deg, "0 (off) or divide 360");
  GLVL_REQUIRE(heading_tolerance_deg >= 0 && heading_tolerance_deg <= 180,
               "LocalizerOptions.heading_tolerance_deg", heading_tolerance_deg, "in [0, 180]");
  GLVL_REQUIRE(max_anisotropy == 0 || max_anisotropy >= 1, "LocalizerOptions.max_anisotropy",
               max_anisotropy, "0 (off) or >= 1");
  GLVL_REQUIRE(turn_tolerance_deg > 0 && turn_tolerance_deg <= 180,
               "LocalizerOptions.turn_tolerance_deg", turn_tolerance_deg, "in (0, 180]");
  GLVL_REQUIRE(uncertainty_scale > 0, "LocalizerOptions.uncertainty_scale", uncertainty_scale,
               "> 0");
  GLVL_REQUIRE(uncertainty_floor_px >= 0, "LocalizerOptions.uncertainty_floor_px",
               uncertainty_floor_px, ">= 0");
  GLVL_REQUIRE(frame_blur_px >= 0 && frame_blur_px <= 10, "LocalizerOptions.frame_blur_px",
               frame_blur_px, "in [0, 10]");
  GLVL_REQUIRE(screen_keep >= 0, "LocalizerOptions.screen_keep", screen_keep,
               ">= 0 (0: no screening)");
  GLVL_REQUIRE(screen_max_features >= 0, "LocalizerOptions.screen_max_features",
               screen_max_features, ">= 0 (0: all)");
  GLVL_REQUIRE(screen_refine_turn_deg >= 0 && screen_refine_turn_deg <= 180,
               "LocalizerOptions.screen_refine_turn_deg", screen_refine_turn_deg,
               "in [0, 180] (0: never)");
  GLVL_REQUIRE(max_frame_size >= 64, "LocalizerOptions.max_frame_size", max_frame_size, ">= 64");
  return index.IsValid(error) && ransac.IsValid(error) && refinement.IsValid(error) &&
         integrity.IsValid(error);
}

void Bind(Config& block, LocalizerOptions* o) {
  block.Read("top_k", &o->top_k);
  block.Read("early_exit_inliers", &o->early_exit_inliers);
  block.Read("scale_search_min_mpp", &o->scale_search_min_mpp);
  block.Read("scale_search_max_mpp", &o->scale_search_max_mpp);
  block.Read("scale_search_step", &o->scale_search_step);
  block.Read("scale_tolerance", &o->scale_tolerance);
  block.Read("rotation_step_deg", &o->rotation_step_deg);
  block.Read("heading_tolerance_deg", &o->heading_tolerance_deg);
  block.Read("turn_tolerance_deg", &o->turn_tolerance_deg);
  block.Read("max_anisotropy", &o->max_anisotropy);
  block.Read("uncertainty_scale", &o->uncertainty_scale);
  block.Read("uncertainty_floor_px", &o->uncertainty_floor_px);
  block.Read("max_frame_size", &o->max_frame_size);
  block.Read("frame_blur_px", &o->frame_blur_px);
}

namespace {

// The `screen` block's fields, which LocalizerOptions keeps as screen_*.
void BindScreen(Config& block, LocalizerOptions* o) {
  block.Read("keep", &o->screen_keep);
  block.Read("max_features", &o->screen_max_features);
  block.Read("refine_turn_deg", &o->screen_refine_turn_deg);
  block.Accept("matcher");  // a matcher plugin's block, which LocalizerComponents creates
}

}  // namespace

LocalizerOptions LocalizerOptions::FromConfig(Config& config) {
  LocalizerOptions options;
  BindBlock(config, "localizer", &options);
  BindBlock(config, "index", &options.index);
  BindBlock(config, "ransac", &options.ransac);
  BindBlock(config, "refinement", &options.refinement);
  options.integrity = IntegrityOptions::FromConfig(config);
  Config screen = config.Block("screen");
  BindScreen(screen, &options);
  screen.CheckNoUnknownKeys();
  ThrowIfInvalid(options, screen.Where());
  return options;
}

}  // namespace glvl
