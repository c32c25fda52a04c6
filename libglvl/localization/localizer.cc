#include "libglvl/localization/localizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "libglvl/georef/geodesy.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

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

namespace {

// Why a fit with too little confidence is not reported, with the evidence behind the number.
std::string RejectionReason(const Fix& fix, double min_confidence) {
  const FixEvidence& e = fix.evidence;
  char text[256];
  std::snprintf(text, sizeof(text),
                "not trusted: confidence %.2f < %.2f (integrity.min_confidence): %d inliers of %d "
                "matches, spread %.2f, anisotropy %.2f",
                fix.confidence, min_confidence, fix.inliers, fix.matches, e.inlier_spread,
                e.anisotropy);
  return text;
}

// Smallest signed difference between two angles, degrees, in (-180, 180].
double AngleDifference(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

// One level of the patch index, with the retriever that describes frames for it (a learned
// vocabulary, VLAD's, belongs to one index).
struct IndexLevel {
  PatchIndex index;
  GlobalDescriptor* retriever = nullptr;
  std::unique_ptr<GlobalDescriptor> own_retriever;  // the fine level's

  // Index pixels <-> map pixels (both glvl convention; index pixels are s map pixels wide).
  cv::Point2d MapFromIndex(const cv::Point2d& p) const {
    const double s = index.map_pixels_per_index_pixel();
    return {(p.x + 0.5) * s - 0.5, (p.y + 0.5) * s - 0.5};
  }
  cv::Point2d IndexFromMap(const cv::Point2d& p) const {
    const double s = index.map_pixels_per_index_pixel();
    return {(p.x + 0.5) / s - 0.5, (p.y + 0.5) / s - 0.5};
  }

  // Each patch's ground radius, metres from its centre to its farthest corner: computed once, on
  // the first frame with a position prior (PriorPatches()), shared by every thread after.
  const std::vector<double>& PatchReach() const {
    std::call_once(reach->once, [&] {
      for (const PatchIndex::Entry& entry : index.entries()) {
        double metres = 0;
        for (const LatLon& corner : entry.patch.corners) {
          metres = std::max(metres, GeodesicDistance(entry.patch.centre, corner));
        }
        reach->metres.push_back(metres);
      }
    });
    return reach->metres;
  }

 private:
  struct Reach {
    std::once_flag once;
    std::vector<double> metres;
  };
  std::unique_ptr<Reach> reach = std::make_unique<Reach>();
};

// One flag per patch of `level`: its footprint reaches into the circle of the frame's position
// prior (its centre closer than the prior's radius plus the patch's own reach).
std::vector<char> PriorPatches(const IndexLevel& level, const FrameMeta& meta) {
  const LatLon prior{*meta.prior_lat, *meta.prior_lon};
  const std::vector<PatchIndex::Entry>& entries = level.index.entries();
  const std::vector<double>& reach = level.PatchReach();
  std::vector<char> allowed;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    allowed.push_back(GeodesicDistance(prior, entries[i].patch.centre) <=
                      *meta.prior_radius_m + reach[i]);
  }
  return allowed;
}

// A frame ready to match: its gray pixels, camera, centre and the resolutions to try.
struct FrameSetup {
  std::string failure;  // non-empty: the frame cannot be localized, and why
  cv::Mat gray;
  std::optional<Camera> camera;
  cv::Point2d centre;                  // principal point, frame pixels
  std::optional<double> expected_mpp;  // from altitude and focal length
  std::vector<double> resizes;         // factors to resize the frame by, one per hypothesis
  // Clockwise turns of the frame content, degrees, in the order tried: {0} when the detector and
  // the retriever are rotation invariant. Only the one that is not sees the turned frame.
  std::vector<double> rotations;
  // With screening, the first `searched` turns are screened together (all of them without a
  // heading: the rotation search); each further one is a fallback, screened only when those
  // before it gave no fix (the heading's reverse).
  std::size_t searched = 1;
  // The index level the frame is matched at: the main one, or the fine one (IndexOptions).
  const struct IndexLevel* level = nullptr;
  // With a position prior (FrameMeta::prior_*), one flag per patch of the level: it reaches into
  // the prior's circle. Empty: every patch.
  std::vector<char> allowed;
  // FrameInput::local_search: the heading's turn only, each candidate with the cheap matcher.
  bool local = false;
};

// The frame's features at one scale: keypoints in (undistorted) frame pixels and its global
// descriptor.
struct PreparedFrame {
  cv::Mat scaled;  // the gray frame at this scale (resized, blurred), for the scale's other turns
  double rotation_deg = 0;  // the turn the detector saw (0 for a rotation-invariant one)
  Features features;
  std::vector<cv::Point2d> points;
  cv::Mat descriptor;
};

// A homography that passed every check, wherever it put the frame: the evidence of competing
// places (FixEvidence::runner_up_inliers).
struct Sighting {
  cv::Point2d centre;  // the frame centre in index pixels
  int inliers = 0;
  bool screened = false;  // found by the screen's matcher
};

// The outcome of matching the frame at one scale and turn against one or more candidate patches.
struct Attempt {
  bool success = false;
  std::string reason;
  bool implausible = false;  // a homography was found, but its scale or heading was rejected
  int failure_inliers = -1;  // without success: the inliers of the failure `reason` is of
  int candidate_patch = -1;
  double retrieval_score = 0;
  int matches = 0;
  int candidates_tried = 0;
  HomographyReport homography;
  std::vector<cv::Point2d> source, target;  // frame pixels, index pixels
  std::vector<Sighting> sightings;           // of this attempt and those it was chosen over
};

}  // namespace

struct Localizer::Impl {
  GeoMap map;
  Config config;
  LocalizerOptions options;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<Matcher> matcher;
  std::unique_ptr<Matcher> screen_matcher;  // when options.screen_keep > 0
  std::unique_ptr<GlobalDescriptor> retriever;  // the main level's; decides rotation invariance
  std::vector<IndexLevel> levels;               // [0] the main index, [1] the fine one if any
  bool index_loaded = false;
  std::string index_rebuild_reason;  // why an index file was not used (Localizer's accessor)
  // Azimuth of the map's up direction at its centre, degrees clockwise from north (the meridian
  // convergence of a projected map; 0 for a north-up geographic one).
  double map_up_deg = 0;

  explicit Impl(const GeoMap& map_in) : map(map_in) {}


  FrameSetup Setup(const cv::Mat& image, const FrameInput& frame) const;
  // The frame at `resize`, turned by `rotation_deg` for what is not rotation invariant. With
  // `same_scale`, a frame prepared at the same resize, its scaled image (and a rotation-invariant
  // detector's features) are taken from it rather than computed again.
  PreparedFrame Prepare(const FrameSetup& setup, double resize, double rotation_deg,
                        const PreparedFrame* same_scale = nullptr) const;
  // The frame against one candidate patch with `with`: matches, robust homography and the
  // plausibility checks (scale against altitude, heading against the prior). With
  // `max_features` > 0, only that many of each side's strongest features.
  Attempt TryCandidate(const Matcher& with, const FrameSetup& setup, const PreparedFrame& prepared,
                       const Candidate& candidate, const FrameMeta& meta,
                       int max_features = 0) const;
  // The frame at one scale and turn against its top-K candidates with the matcher, the best by
  // inliers; stops early on a strong one.
  Attempt Match(const Matcher& with, const FrameSetup& setup, const PreparedFrame& prepared,
                const FrameMeta& meta) const;
  // The best attempt at one scale: with screening (options.screen_keep > 0), every turn's
  // candidates screened, the best kept for the matcher; otherwise the turns in order, each a
  // fallback of the one before. Counts the patches matched in *candidates_tried.
  Attempt MatchScale(const FrameSetup& setup, double resize, const FrameMeta& meta,
                     int* candidates_tried) const;
  // The evidence of the chosen attempt `best`, refined to H (frame -> index pixels), which puts
  // the frame centre at `centre_index` with `frame_mpp` metres per frame pixel, against every fit
  // of the frame (`sightings`).
  FixEvidence Evidence(const FrameSetup& setup, const Attempt& best, const cv::Matx33d& H,
                       const cv::Point2d& centre_index, double frame_mpp,
                       const std::vector<Sighting>& sightings) const;
};

Localizer::Localizer(const GeoMap& map, Config config, const std::string& index_path,
                     const ProgressCallback& progress)
    : impl_(std::make_unique<Impl>(map)) {
  Impl& impl = *impl_;
  Config detector_block = config.Block("detector");
  impl.detector = DetectorRegistry().Create(detector_block);
  Config matcher_block = config.Block("matcher");
  impl.matcher = MatcherRegistry().Create(matcher_block);
  Config retriever_block = config.Block("retriever");
  impl.retriever = GlobalDescriptorRegistry().Create(retriever_block);
  impl.options = LocalizerOptions::FromConfig(config);
  if (impl.options.screen_keep > 0) {
    // Mutual nearest neighbours without a ratio test unless the config names another matcher.
    Config block = config.Block("screen").Block("matcher");
    if (!block.Has("name")) {
      block.Set("name", std::string("bruteforce"));
      if (!block.Has("ratio")) block.Set("ratio", 1.0);
      if (!block.Has("mutual")) block.Set("mutual", true);
    }
    impl.screen_matcher = MatcherRegistry().Create(block);
  }
  const cv::Point2d map_centre((map.width() - 1) / 2.0, (map.height() - 1) / 2.0);
  impl.map_up_deg = GeodesicAzimuth(map.PixelToWgs84(map_centre),
                                    map.PixelToWgs84(map_centre + cv::Point2d(0, -10)));
  config.Accept("preset");  // the name of the preset it was resolved from (ResolveConfig())
  config.Accept("tracking");  // the flight runner's (TrackingOptions, libglvl/tracking)
  config.CheckNoUnknownKeys();
  impl.config = config;
  // The config blocks, and for learned plugins the model files they load.
  const auto described = [](const Config& block, const std::string& fingerprint) {
    return block.ToYaml() + (fingerprint.empty() ? "" : "fingerprint: " + fingerprint + "\n");
  };
  // The main level, and the fine one when the index options ask for it (each its own cache file,
  // "<index>-fine.idx", and its own retriever: VLAD learns its vocabulary on its index).
  const std::vector<IndexOptions> level_options = impl.options.index.Levels(map);
  impl.index_loaded = true;
  for (std::size_t l = 0; l < level_options.size(); ++l) {
    IndexLevel level;
    if (l == 0) {
      level.retriever = impl.retriever.get();
    } else {
      Config block = config.Block("retriever");
      level.own_retriever = GlobalDescriptorRegistry().Create(block);
      level.retriever = level.own_retriever.get();
    }
    std::string path = index_path;
    if (l > 0 && !path.empty()) {
      const std::size_t dot = path.rfind(".idx");
      path = dot != std::string::npos && dot + 4 == path.size()
                 ? path.substr(0, dot) + "-fine.idx"
                 : path + "-fine";
    }
    const std::string signature = PatchIndex::Signature(
        map, level_options[l], described(detector_block, impl.detector->Fingerprint()),
        described(retriever_block, impl.retriever->Fingerprint()));
    bool loaded = false;
    if (!path.empty() && std::filesystem::exists(path)) {
      try {
        level.index =
            PatchIndex::Load(path, map, level_options[l], level.retriever, signature);
        loaded = true;
      } catch (const std::exception& e) {
        // Built for another map or configuration, by another glvl version, or damaged: the file
        // is a cache, so it is rebuilt below and overwritten, and the reason kept for the caller.
        impl.index_rebuild_reason += (impl.index_rebuild_reason.empty() ? "" : "; ") +
                                     std::string(e.what());
      }
    }
    if (!loaded) {
      level.index = PatchIndex::Build(map, level_options[l], *impl.detector, level.retriever,
                                      signature, progress);
      if (!path.empty()) level.index.Save(path, *level.retriever);
    }
    impl.index_loaded = impl.index_loaded && loaded;
    impl.levels.push_back(std::move(level));
  }
}

Localizer::~Localizer() = default;

const GeoMap& Localizer::map() const { return impl_->map; }
const PatchIndex& Localizer::index() const { return impl_->levels.front().index; }
const PatchIndex* Localizer::fine_index() const {
  return impl_->levels.size() > 1 ? &impl_->levels[1].index : nullptr;
}
const LocalizerOptions& Localizer::options() const { return impl_->options; }
const Config& Localizer::config() const { return impl_->config; }
bool Localizer::index_loaded() const { return impl_->index_loaded; }

const std::string& Localizer::index_rebuild_reason() const { return impl_->index_rebuild_reason; }

FrameSetup Localizer::Impl::Setup(const cv::Mat& image, const FrameInput& frame) const {
  FrameSetup setup;
  if (image.empty()) {
    setup.failure = "empty image";
    return setup;
  }
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    setup.failure = "expected an 8-bit gray or BGR image";
    return setup;
  }
  setup.gray = image;
  if (image.channels() == 3) cv::cvtColor(image, setup.gray, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(setup.gray, mean, stddev);
  if (stddev[0] < 2.0) {
    setup.failure = "blank frame: no texture to match";
    return setup;
  }
  const cv::Mat& gray = setup.gray;
  try {
    setup.camera = FrameCamera(frame, gray.size());
  } catch (const std::invalid_argument& e) {
    setup.failure = e.what();
    return setup;
  }
  setup.centre = PrincipalPoint(setup.camera, gray.size());
  // Frame ground resolutions to try, as resize factors towards the index resolution.
  std::vector<double> hypotheses;
  if (setup.camera && frame.meta.rel_alt_m && *frame.meta.rel_alt_m > 0) {
    setup.expected_mpp = *frame.meta.rel_alt_m / ((setup.camera->fx + setup.camera->fy) / 2);
    hypotheses.push_back(*setup.expected_mpp);
  } else {
    for (double mpp = options.scale_search_min_mpp; mpp <= options.scale_search_max_mpp * 1.0001;
         mpp *= options.scale_search_step) {
      hypotheses.push_back(mpp);
    }
  }
  // The fine level for a frame whose shorter side would have too few pixels at the main one
  // (known only with the altitude; a scale search stays at the main level).
  setup.level = &levels.front();
  if (levels.size() > 1 && setup.expected_mpp) {
    const double shorter = std::min(gray.cols, gray.rows) *
                           std::min(1.0, *setup.expected_mpp / levels[0].index.resolution_m());
    if (shorter < options.index.fine_frame_px) setup.level = &levels[1];
  }
  const PatchIndex& index = setup.level->index;
  if (frame.meta.prior_lat || frame.meta.prior_lon || frame.meta.prior_radius_m) {
    if (!frame.meta.HasValidPrior()) {  // a bad prior is this frame's, not the run's, failure
      setup.failure = "the position prior (" + frame.meta.ToString() +
                      ") needs prior_lat, prior_lon and prior_radius_m, |lat| <= 90, |lon| <= "
                      "180 and a radius > 0";
      return setup;
    }
    setup.allowed = PriorPatches(*setup.level, frame.meta);
    if (std::find(setup.allowed.begin(), setup.allowed.end(), 1) == setup.allowed.end()) {
      setup.failure = GLVL_MESSAGE("the prior " << frame.meta.prior_lat.value() << ", "
                                                << frame.meta.prior_lon.value() << " (radius "
                                                << frame.meta.prior_radius_m.value()
                                                << " m) reaches no patch of the map");
      return setup;
    }
  }
  const double longest = std::max(gray.cols, gray.rows);
  for (double mpp : hypotheses) {
    double resize = std::min(1.0, mpp / index.resolution_m());
    resize = std::max(std::min(resize, options.max_frame_size / longest), 32.0 / longest);
    // Every hypothesis finer than the index resolution clamps to the same factor: try it once.
    if (std::find(setup.resizes.begin(), setup.resizes.end(), resize) == setup.resizes.end()) {
      setup.resizes.push_back(resize);
    }
  }
  // Turning the content clockwise by the heading puts north up; less the map's up azimuth, the
  // map's up.
  const bool invariant = detector->RotationInvariant() && retriever->RotationInvariant();
  const double first =
      invariant || !frame.meta.yaw_deg ? 0 : std::fmod(*frame.meta.yaw_deg - map_up_deg + 720, 360);
  setup.rotations = {first};
  if (!invariant && options.rotation_step_deg > 0) {
    const int steps = static_cast<int>(std::lround(360 / options.rotation_step_deg));
    // With a heading only its opposite is a fallback: a compass is not 45 degrees off, but a
    // DJI gimbal yaw can read the reverse of the image's up. Without one, every step.
    std::vector<int> order;
    if (frame.meta.yaw_deg) {
      if (steps % 2 == 0) order.push_back(steps / 2);
    } else {
      for (int i = 1; i < steps; ++i) order.push_back(i);
    }
    for (int i : order) {
      setup.rotations.push_back(std::fmod(first + i * options.rotation_step_deg, 360.0));
    }
    if (!frame.meta.yaw_deg) setup.searched = setup.rotations.size();
  }
  if (frame.local_search) {  // the tracker's heading: no reverse, no search
    setup.local = true;
    setup.rotations.resize(1);
    setup.searched = 1;
  }
  return setup;
}

PreparedFrame Localizer::Impl::Prepare(const FrameSetup& setup, double resize, double rotation_deg,
                                       const PreparedFrame* same_scale) const {
  PreparedFrame prepared;
  const cv::Mat& gray = setup.gray;
  cv::Mat scaled = gray;
  if (same_scale != nullptr) {
    scaled = same_scale->scaled;
  } else {
    if (resize != 1.0) cv::resize(gray, scaled, cv::Size(), resize, resize, cv::INTER_AREA);
    if (options.frame_blur_px > 0) {
      cv::Mat blurred;
      cv::GaussianBlur(scaled, blurred, cv::Size(), options.frame_blur_px);
      scaled = blurred;
    }
  }
  prepared.scaled = scaled;
  const bool turn_detector = !detector->RotationInvariant();
  prepared.rotation_deg = turn_detector ? rotation_deg : 0;
  // `turned`: `scaled` turned clockwise on a canvas that holds all of it, the corners filled
  // with the frame's mean (a learned model normalises over the whole input), and a mask that
  // keeps keypoints two cells off the corners' edges. Only a detector or retriever that is not
  // rotation invariant sees it.
  cv::Mat turned = scaled, mask;
  cv::Matx23d scaled_from_turned(1, 0, 0, 0, 1, 0);
  if (rotation_deg != 0) {
    const cv::Point2f middle((scaled.cols - 1) / 2.0f, (scaled.rows - 1) / 2.0f);
    // OpenCV's angle turns the content counterclockwise on screen.
    cv::Mat turn = cv::getRotationMatrix2D(middle, -rotation_deg, 1.0);
    const cv::Rect2f bounds = cv::RotatedRect(middle, scaled.size(), rotation_deg).boundingRect2f();
    const cv::Size canvas(cvCeil(bounds.width), cvCeil(bounds.height));
    turn.at<double>(0, 2) += (canvas.width - 1) / 2.0 - middle.x;
    turn.at<double>(1, 2) += (canvas.height - 1) / 2.0 - middle.y;
    // Into a buffer of its own: `turned` shares `scaled`'s pixels (the frame's own at resize 1,
    // and the scale's other turns reuse them), which a warp onto a canvas of the same size (a
    // half turn) would overwrite.
    cv::Mat warped;
    cv::warpAffine(scaled, warped, turn, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                   cv::mean(scaled));
    turned = warped;
    cv::warpAffine(cv::Mat(scaled.size(), CV_8U, cv::Scalar(255)), mask, turn, canvas,
                   cv::INTER_NEAREST, cv::BORDER_CONSTANT);
    cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(33, 33)));
    cv::Mat inverse;
    cv::invertAffineTransform(turn, inverse);
    scaled_from_turned = cv::Matx23d(inverse);
  }
  if (!turn_detector && same_scale != nullptr) {
    prepared.features = same_scale->features;
    prepared.points = same_scale->points;
  } else {
    prepared.features = turn_detector ? detector->Detect(turned, mask) : detector->Detect(scaled);
    const cv::Matx23d scaled_from_detected =
        turn_detector ? scaled_from_turned : cv::Matx23d(1, 0, 0, 0, 1, 0);
    // Keypoints in frame pixels, undistorted when the camera has distortion.
    const double sx = static_cast<double>(gray.cols) / scaled.cols;
    const double sy = static_cast<double>(gray.rows) / scaled.rows;
    for (const cv::KeyPoint& keypoint : prepared.features.keypoints) {
      const cv::Vec2d p = scaled_from_detected * cv::Vec3d(keypoint.pt.x, keypoint.pt.y, 1);
      prepared.points.push_back({(p[0] + 0.5) * sx - 0.5, (p[1] + 0.5) * sy - 0.5});
    }
    if (setup.camera) prepared.points = setup.camera->Undistort(prepared.points);
  }
  // VLAD pools the features; a learned retriever describes the pixels, turned when it must be.
  prepared.descriptor =
      setup.level->retriever->Describe(retriever->RotationInvariant() ? scaled : turned,
                                       prepared.features);
  return prepared;
}

Attempt Localizer::Impl::TryCandidate(const Matcher& with, const FrameSetup& setup,
                                       const PreparedFrame& prepared, const Candidate& candidate,
                                       const FrameMeta& meta, int max_features) const {
  Attempt attempt;
  attempt.candidate_patch = candidate.patch;
  attempt.retrieval_score = candidate.score;
  attempt.candidates_tried = 1;
  const PatchIndex& index = setup.level->index;
  const PatchIndex::Entry& entry = index.entries()[candidate.patch];
  const int min_inliers = options.ransac.min_inliers;
  if (entry.features.empty()) {
    attempt.reason = "the patch has no features";
    attempt.homography.num_inliers = -1;  // never the best failure to report
    return attempt;
  }
  const auto first = [max_features](const Features& features) {
    return max_features > 0 ? FirstFeatures(features, max_features) : features;
  };
  const std::vector<cv::DMatch> matches = max_features > 0
                                              ? with.Match(first(prepared.features),
                                                           first(entry.features))
                                              : with.Match(prepared.features, entry.features);
  for (const cv::DMatch& match : matches) {
    attempt.source.push_back(prepared.points[match.queryIdx]);
    attempt.target.push_back(
        setup.level->IndexFromMap(entry.features.keypoints[match.trainIdx].pt));
  }
  attempt.matches = static_cast<int>(matches.size());
  HomographyReport& report = attempt.homography;
  if (attempt.matches < min_inliers) {
    report.reason = GLVL_MESSAGE("only " << matches.size() << " matches, need " << min_inliers);
  } else {
    report = EstimateHomography(attempt.source, attempt.target, options.ransac);
  }
  if (report.success) {
    // Plausibility: the ground scale and heading the homography implies.
    const double mpp =
        HomographyScale(report.target_from_source, setup.centre) * index.resolution_m();
    if (options.max_anisotropy > 0) {
      const double anisotropy = HomographyAnisotropy(report.target_from_source, setup.centre);
      if (anisotropy > options.max_anisotropy) {
        report.success = false;
        attempt.implausible = true;
        report.reason = GLVL_MESSAGE("the homography stretches the frame " << anisotropy
                                     << " times more one way than the other (more than "
                                     << "max_anisotropy " << options.max_anisotropy
                                     << "): not a view of flat ground");
      }
    }
    if (report.success && setup.expected_mpp && options.scale_tolerance > 0) {
      const double ratio = mpp / *setup.expected_mpp;
      if (ratio > options.scale_tolerance || ratio < 1 / options.scale_tolerance) {
        report.success = false;
        attempt.implausible = true;
        report.reason = GLVL_MESSAGE("scale " << mpp << " m/px, expected " << *setup.expected_mpp
                                              << " from altitude and focal length");
      }
    }
    if (report.success && !detector->RotationInvariant() && options.turn_tolerance_deg < 180) {
      const double turn = ImageRotationDeg(report.target_from_source, setup.centre);
      if (std::abs(AngleDifference(turn, prepared.rotation_deg)) > options.turn_tolerance_deg) {
        report.success = false;
        attempt.implausible = true;
        report.reason = GLVL_MESSAGE("the homography turns the frame " << turn
                                     << " deg, matched at a turn of " << prepared.rotation_deg
                                     << " deg (more than turn_tolerance_deg "
                                     << options.turn_tolerance_deg << ")");
      }
    }
    if (report.success && meta.yaw_deg && options.heading_tolerance_deg > 0) {
      const double heading = ImageRotationDeg(report.target_from_source, setup.centre);
      if (std::abs(AngleDifference(heading, *meta.yaw_deg)) > options.heading_tolerance_deg) {
        report.success = false;
        attempt.implausible = true;
        report.reason =
            GLVL_MESSAGE("heading " << heading << " deg, the prior is " << *meta.yaw_deg);
      }
    }
  }
  attempt.success = report.success;
  attempt.reason = report.reason;
  if (attempt.success) {
    attempt.sightings.push_back({ApplyHomography(report.target_from_source, setup.centre),
                                 report.num_inliers, &with == screen_matcher.get()});
  }
  return attempt;
}

namespace {

// Keeps the better of `best` and `attempt` (a success with more inliers) in `best`; a failure
// with more inliers than the failures so far (best->failure_inliers) gives `best` its reason.
void KeepBetter(Attempt attempt, Attempt* best) {
  best->candidates_tried += attempt.candidates_tried;
  const int tried = best->candidates_tried;
  std::vector<Sighting> sightings = std::move(best->sightings);
  sightings.insert(sightings.end(), attempt.sightings.begin(), attempt.sightings.end());
  if (attempt.success &&
      (!best->success || attempt.homography.num_inliers > best->homography.num_inliers)) {
    *best = std::move(attempt);
    best->candidates_tried = tried;
  } else if (!best->success && !attempt.success &&
             attempt.homography.num_inliers > best->failure_inliers) {
    best->failure_inliers = attempt.homography.num_inliers;
    best->reason = GLVL_MESSAGE("no candidate patch gave an acceptable homography (best: patch "
                                << attempt.candidate_patch << ", " << attempt.reason << ")");
  }
  best->sightings = std::move(sightings);
}

}  // namespace

Attempt Localizer::Impl::Match(const Matcher& with, const FrameSetup& setup,
                               const PreparedFrame& prepared, const FrameMeta& meta) const {
  Attempt best;
  const int min_inliers = options.ransac.min_inliers;
  if (static_cast<int>(prepared.features.size()) < min_inliers) {
    best.reason = GLVL_MESSAGE("only " << prepared.features.size()
                                       << " features in the frame, need " << min_inliers);
    return best;
  }
  const std::vector<Candidate> candidates =
      setup.level->index.TopK(prepared.descriptor, options.top_k, setup.allowed);
  if (candidates.empty()) {
    best.reason = "the map has no patch with data";
    return best;
  }
  for (const Candidate& candidate : candidates) {
    KeepBetter(TryCandidate(with, setup, prepared, candidate, meta), &best);
    if (best.success && options.early_exit_inliers > 0 &&
        best.homography.num_inliers >= options.early_exit_inliers) {
      break;
    }
  }
  return best;
}

Attempt Localizer::Impl::MatchScale(const FrameSetup& setup, double resize, const FrameMeta& meta,
                                    int* candidates_tried) const {
  std::vector<PreparedFrame> turns;  // the first turn's scaled image serves the others
  turns.reserve(setup.rotations.size());
  const auto prepare = [&](double rotation) -> const PreparedFrame& {
    turns.push_back(Prepare(setup, resize, rotation, turns.empty() ? nullptr : &turns.front()));
    return turns.back();
  };
  if (options.screen_keep == 0 || setup.local) {
    // The turns in order: a further turn only when the ones before gave no fix. A local search
    // matches with the screen's cheap matcher, over all the features (there is no far-off patch
    // for it to confuse the frame with).
    const Matcher& with = setup.local && screen_matcher ? *screen_matcher : *matcher;
    Attempt first;
    for (double rotation : setup.rotations) {
      Attempt attempt = Match(with, setup, prepare(rotation), meta);
      *candidates_tried += attempt.candidates_tried;
      if (attempt.success) return attempt;
      if (turns.size() == 1) first = std::move(attempt);
    }
    return first;
  }
  // Screening, a group of turns at a time (the searched turns, then each fallback): every
  // (turn, candidate) pair with the cheap matcher, ranked by its inliers (an implausible
  // homography last, ties in retrieval order). The best go to the matcher, unless the best
  // screen is strong already (early_exit_inliers): then it is the attempt.
  struct Hypothesis {
    std::size_t turn;
    Candidate candidate;
    int score;
    Attempt screened;
  };
  Attempt best;
  const int min_inliers = options.ransac.min_inliers;
  std::vector<Sighting> screened_sightings;  // of every screened pair, joined to the result
  const auto with_screened = [&screened_sightings](Attempt attempt) {
    attempt.sightings.insert(attempt.sightings.end(), screened_sightings.begin(),
                             screened_sightings.end());
    return attempt;
  };
  for (std::size_t begin = 0; begin < setup.rotations.size() && !best.success;) {
    const std::size_t end = begin == 0 ? setup.searched : begin + 1;
    std::vector<Hypothesis> hypotheses;
    for (std::size_t turn = begin; turn < end; ++turn) {
      const PreparedFrame& prepared = prepare(setup.rotations[turn]);
      if (static_cast<int>(prepared.features.size()) < min_inliers) {
        if (best.reason.empty()) {
          best.reason = GLVL_MESSAGE("only " << prepared.features.size()
                                             << " features in the frame, need " << min_inliers);
        }
        continue;
      }
      for (const Candidate& candidate :
           setup.level->index.TopK(prepared.descriptor, options.top_k, setup.allowed)) {
        Attempt screened = TryCandidate(*screen_matcher, setup, prepared, candidate, meta,
                                        options.screen_max_features);
        ++*candidates_tried;
        screened_sightings.insert(screened_sightings.end(), screened.sightings.begin(),
                                  screened.sightings.end());
        screened.sightings.clear();
        const int score = screened.implausible ? -1 : screened.homography.num_inliers;
        hypotheses.push_back({turn, candidate, score, std::move(screened)});
      }
    }
    begin = end;
    if (hypotheses.empty()) {
      if (best.reason.empty()) best.reason = "the map has no patch with data";
      continue;
    }
    std::stable_sort(hypotheses.begin(), hypotheses.end(),
                     [](const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; });
    Attempt& strongest = hypotheses.front().screened;
    if (strongest.success && options.early_exit_inliers > 0 &&
        strongest.homography.num_inliers >= options.early_exit_inliers) {
      strongest.candidates_tried = 0;  // counted above
      *candidates_tried += best.candidates_tried;
      return with_screened(std::move(strongest));
    }
    hypotheses.resize(std::min(hypotheses.size(), static_cast<std::size_t>(options.screen_keep)));
    Attempt group;
    for (const Hypothesis& hypothesis : hypotheses) {
      // Upright by the screen's homography when it turns the frame away from the screened turn.
      const PreparedFrame* prepared = &turns[hypothesis.turn];
      std::optional<PreparedFrame> upright;
      const Attempt& screened = hypothesis.screened;
      if (screened.success && options.screen_refine_turn_deg > 0 &&
          !(detector->RotationInvariant() && retriever->RotationInvariant())) {
        const double turn = std::fmod(
            ImageRotationDeg(screened.homography.target_from_source, setup.centre) + 720, 360);
        if (std::abs(AngleDifference(turn, setup.rotations[hypothesis.turn])) >
            options.screen_refine_turn_deg) {
          upright = Prepare(setup, resize, turn, &turns.front());
          prepared = &*upright;
        }
      }
      KeepBetter(TryCandidate(*matcher, setup, *prepared, hypothesis.candidate, meta), &group);
      if (group.success && options.early_exit_inliers > 0 &&
          group.homography.num_inliers >= options.early_exit_inliers) {
        break;
      }
    }
    // The first group's failure is the one reported.
    if (group.success || best.reason.empty()) {
      group.candidates_tried += best.candidates_tried;
      best = std::move(group);
    } else {
      best.candidates_tried += group.candidates_tried;
    }
  }
  *candidates_tried += best.candidates_tried;
  return with_screened(std::move(best));
}

FixEvidence Localizer::Impl::Evidence(const FrameSetup& setup, const Attempt& best,
                                      const cv::Matx33d& H, const cv::Point2d& centre_index,
                                      double frame_mpp,
                                      const std::vector<Sighting>& sightings) const {
  FixEvidence evidence;
  const PatchIndex& index = setup.level->index;
  const double s = index.map_pixels_per_index_pixel();
  const double patch_area = index.entries()[best.candidate_patch].features.extent.area() / (s * s);
  if (patch_area > 0) {
    evidence.log10_nfa = HomographyLog10Nfa(best.source, best.target, H, patch_area);
  }
  evidence.inlier_ratio =
      best.matches > 0 ? static_cast<double>(best.homography.num_inliers) / best.matches : 0;
  std::vector<cv::Point2f> inliers;
  for (std::size_t i = 0; i < best.source.size(); ++i) {
    if (best.homography.inlier_mask[i]) inliers.emplace_back(best.source[i]);
  }
  if (inliers.size() >= 3) {
    std::vector<cv::Point2f> hull;
    cv::convexHull(inliers, hull);
    evidence.inlier_spread =
        std::min(1.0, cv::contourArea(hull) / (static_cast<double>(setup.gray.total())));
  }
  evidence.anisotropy = HomographyAnisotropy(H, setup.centre);
  if (setup.expected_mpp) evidence.scale_ratio = frame_mpp / *setup.expected_mpp;
  const double near_px = FixEvidence::kRunnerUpDistanceM / index.resolution_m();
  for (const Sighting& sighting : sightings) {
    const cv::Point2d d = sighting.centre - centre_index;
    const bool here = d.dot(d) <= near_px * near_px;
    int* slot = nullptr;  // the matcher's fits here are the fix itself
    if (sighting.screened) {
      slot = here ? &evidence.screen_inliers : &evidence.screen_runner_up_inliers;
    } else if (!here) {
      slot = &evidence.runner_up_inliers;
    }
    if (slot != nullptr) *slot = std::max(*slot, sighting.inliers);
  }
  return evidence;
}

Fix Localizer::Localize(const cv::Mat& image, const FrameInput& frame) const {
  const Impl& impl = *impl_;
  Timer timer;
  Fix fix;
  const auto fail = [&](const std::string& reason) {
    fix.success = false;
    fix.reason = reason;
    fix.time_s = timer.Seconds();
    return fix;
  };
  const FrameSetup setup = impl.Setup(image, frame);
  if (!setup.failure.empty()) return fail(setup.failure);
  const cv::Point2d& centre = setup.centre;
  Attempt best;
  // Without a fix, the reason of the scale whose best failure had the most inliers (the first
  // scale's on ties).
  std::string first_reason;
  int failure_inliers = -2;
  std::vector<Sighting> sightings;  // of every scale
  for (double resize : setup.resizes) {
    int tried = 0;
    Attempt attempt = impl.MatchScale(setup, resize, frame.meta, &tried);
    fix.candidates_tried += tried;
    sightings.insert(sightings.end(), attempt.sightings.begin(), attempt.sightings.end());
    if (!attempt.success && attempt.failure_inliers > failure_inliers) {
      failure_inliers = attempt.failure_inliers;
      first_reason = attempt.reason;
    }
    if (attempt.success &&
        (!best.success || attempt.homography.num_inliers > best.homography.num_inliers)) {
      best = std::move(attempt);
      if (impl.options.early_exit_inliers > 0 &&
          best.homography.num_inliers >= impl.options.early_exit_inliers) {
        break;
      }
    }
  }
  if (!best.success) {
    return fail(first_reason.empty() ? "no acceptable homography at any scale" : first_reason);
  }

  // Refine on the inliers and propagate the covariance to the frame centre.
  cv::Matx33d H = best.homography.target_from_source;
  double s_cov_m = 0;
  const RefinementReport refined = RefineHomography(
      best.source, best.target, best.homography.inlier_mask, H, impl.options.refinement);
  const IndexLevel& level = *setup.level;
  const double res = level.index.resolution_m();
  if (refined.success) H = refined.target_from_source;
  // The covariance's 68% radius (RadialGaussianQuantile): trace = 2 sigma^2 for an isotropic
  // error; without a covariance, the residual RMS over the inliers' degrees of freedom.
  const double radial_68 = RadialGaussianQuantile(kOneSigmaProbability);
  if (refined.success && refined.has_covariance) {
    const cv::Matx22d cov = MapPointCovariance(H, refined.covariance, centre);
    s_cov_m = radial_68 / std::sqrt(2.0) * std::sqrt(std::max(0.0, cov(0, 0) + cov(1, 1))) * res;
  } else {
    const double rms = refined.success ? refined.final_rms_px : 1.0;
    s_cov_m = radial_68 * rms * res / std::sqrt(std::max(1, best.homography.num_inliers - 4));
  }
  const cv::Point2d centre_index = ApplyHomography(H, centre);
  if (!std::isfinite(centre_index.x) || !std::isfinite(centre_index.y)) {
    return fail("the homography sends the frame centre to infinity");
  }
  const double s = level.index.map_pixels_per_index_pixel();
  const cv::Matx33d map_from_index(s, 0, 0.5 * s - 0.5, 0, s, 0.5 * s - 0.5, 0, 0, 1);
  fix.map_from_frame = map_from_index * H;
  const FramePose pose = MapFramePose(impl.map, fix.map_from_frame, centre);
  const LatLon& position = pose.position;
  if (frame.meta.prior_lat) {  // a patch can reach into the prior's circle, the fit still not
    const double off = GeodesicDistance({*frame.meta.prior_lat, *frame.meta.prior_lon}, position);
    if (off > *frame.meta.prior_radius_m) {
      return fail(GLVL_MESSAGE("the fit puts the frame " << std::lround(off)
                                                         << " m from its prior, outside its radius "
                                                         << *frame.meta.prior_radius_m << " m"));
    }
  }

  const LocalizerOptions& options = impl.options;
  fix.lat = position.lat;
  fix.lon = position.lon;
  fix.heading_deg = pose.heading_deg;
  const double map_accuracy_m = options.integrity.MapAccuracy(impl.map.meters_per_pixel());
  fix.sigma_m = std::sqrt(std::pow(options.uncertainty_scale * s_cov_m, 2) +
                          std::pow(options.uncertainty_floor_px * res, 2) +
                          std::pow(map_accuracy_m, 2));
  fix.pl_m = ProtectionLevel(fix.sigma_m, options.integrity.risk);
  fix.inliers = best.homography.num_inliers;
  fix.matches = best.matches;
  fix.patch = best.candidate_patch;
  fix.retrieval_score = best.retrieval_score;
  fix.frame_mpp = HomographyScale(H, centre) * res;
  fix.evidence = impl.Evidence(setup, best, H, centre_index, fix.frame_mpp, sightings);
  fix.confidence = options.integrity.model.Confidence(fix.evidence, fix.inliers);
  if (fix.confidence < options.integrity.min_confidence) {
    fix.rejected = true;
    return fail(RejectionReason(fix, options.integrity.min_confidence));
  }
  fix.success = true;
  fix.time_s = timer.Seconds();
  return fix;
}

FramePose MapFramePose(const GeoMap& map, const cv::Matx33d& map_from_frame,
                       const cv::Point2d& centre) {
  const cv::Point2d centre_map = ApplyHomography(map_from_frame, centre);
  FramePose pose;
  pose.position = map.PixelToWgs84(centre_map);
  // The mapped turn of the frame's up edge, from the map's up, plus the map's up azimuth there.
  const LatLon north_of = map.PixelToWgs84(centre_map + cv::Point2d(0, -10));
  pose.heading_deg = std::fmod(
      GeodesicAzimuth(pose.position, north_of) + ImageRotationDeg(map_from_frame, centre) + 720.0,
      360.0);
  return pose;
}

cv::Matx33d NadirMapFromFrame(const GeoMap& map, const FramePose& pose, double frame_mpp,
                              const cv::Point2d& centre) {
  const cv::Point2d at = map.Wgs84ToPixel(pose.position);
  const double map_up = GeodesicAzimuth(pose.position, map.PixelToWgs84(at + cv::Point2d(0, -10)));
  // Turned clockwise (y down) by the heading less the map's up there, scaled, moved onto `at`.
  const double t = (pose.heading_deg - map_up) * CV_PI / 180;
  const double s = frame_mpp / map.meters_per_pixel();
  const cv::Matx33d to_origin(1, 0, -centre.x, 0, 1, -centre.y, 0, 0, 1);
  const cv::Matx33d turn(s * std::cos(t), -s * std::sin(t), 0, s * std::sin(t), s * std::cos(t),
                         0, 0, 0, 1);
  const cv::Matx33d move(1, 0, at.x, 0, 1, at.y, 0, 0, 1);
  return move * turn * to_origin;
}

std::optional<Camera> FrameCamera(const FrameInput& frame, const cv::Size& size) {
  if (frame.camera) return frame.camera->Resized(size.width, size.height);  // itself at its size
  if (frame.meta.focal_35mm) {
    return Camera::FromFocal35mm(size.width, size.height, *frame.meta.focal_35mm);
  }
  return std::nullopt;
}

cv::Point2d PrincipalPoint(const std::optional<Camera>& camera, const cv::Size& size) {
  if (!camera) return {(size.width - 1) / 2.0, (size.height - 1) / 2.0};
  const Camera resized = camera->Resized(size.width, size.height);  // itself at its own size
  return {resized.cx, resized.cy};
}

std::vector<Candidate> Localizer::Retrieve(const cv::Mat& image, const FrameInput& frame,
                                           int k) const {
  const FrameSetup setup = impl_->Setup(image, frame);
  if (!setup.failure.empty()) return {};
  return setup.level->index.TopK(
      impl_->Prepare(setup, setup.resizes.front(), setup.rotations.front()).descriptor, k,
      setup.allowed);
}

}  // namespace glvl
