#include "libglvl/localization/localizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/localizer_internal.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {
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


}  // namespace

LocalizerComponents LocalizerComponents::FromConfig(Config& config) {
  LocalizerComponents components;
  Config detector_block = config.Block("detector");
  components.detector = DetectorRegistry().Create(detector_block);
  Config matcher_block = config.Block("matcher");
  components.matcher = MatcherRegistry().Create(matcher_block);
  Config retriever_block = config.Block("retriever");
  components.retriever = GlobalDescriptorRegistry().Create(retriever_block);
  components.options = LocalizerOptions::FromConfig(config);
  if (components.options.screen_keep > 0) {
    Config block = config.Block("screen").Block("matcher");
    if (!block.Has("name")) {
      block.Set("name", std::string("bruteforce"));
      if (!block.Has("ratio")) block.Set("ratio", 1.0);
      if (!block.Has("mutual")) block.Set("mutual", true);
    }
    components.screen_matcher = MatcherRegistry().Create(block);
  }
  config.Accept("preset");  // the name of the preset it was resolved from (ResolveConfig())
  config.Accept("tracking");  // the flight runner's (TrackingOptions, libglvl/tracking)
  config.CheckNoUnknownKeys();
  return components;
}

std::vector<IndexLevelFile> IndexLevelFiles(const GeoMap& map, const Config& config,
                                            const IndexOptions& index, const Detector& detector,
                                            const GlobalDescriptor& retriever,
                                            const std::string& index_path) {
  // The config blocks, and for learned plugins the model files they load.
  const auto described = [](const Config& block, const std::string& fingerprint) {
    return block.ToYaml() + (fingerprint.empty() ? "" : "fingerprint: " + fingerprint + "\n");
  };
  const std::string detector_yaml = described(config.Block("detector"), detector.Fingerprint());
  const std::string retriever_yaml = described(config.Block("retriever"), retriever.Fingerprint());
  std::vector<IndexLevelFile> files;
  for (const IndexOptions& options : index.Levels(map)) {
    std::string path = index_path;
    if (!files.empty() && !path.empty()) {
      const std::size_t dot = path.rfind(".idx");
      path = dot != std::string::npos && dot + 4 == path.size()
                 ? path.substr(0, dot) + "-fine.idx"
                 : path + "-fine";
    }
    files.push_back({options,
                     PatchIndex::Signature(map, options, detector_yaml, retriever_yaml,
                                           detector.ContextPx()),
                     path});
  }
  return files;
}

Localizer::Localizer(const GeoMap& map, const Config& given, const std::string& index_path,
                     const ProgressCallback& progress)
    : impl_(std::make_unique<Impl>(map)) {
  Impl& impl = *impl_;
  Config config = given.Clone();  // resolved here, leaving the caller's as it was
  LocalizerComponents components = LocalizerComponents::FromConfig(config);
  impl.detector = std::move(components.detector);
  impl.matcher = std::move(components.matcher);
  impl.screen_matcher = std::move(components.screen_matcher);
  impl.retriever = std::move(components.retriever);
  impl.options = components.options;
  const cv::Point2d map_centre((map.width() - 1) / 2.0, (map.height() - 1) / 2.0);
  impl.map_up_deg = GeodesicAzimuth(map.PixelToWgs84(map_centre),
                                    map.PixelToWgs84(map_centre + cv::Point2d(0, -10)));
  impl.config = config;
  // The main level, and the fine one when the index options ask for it (each its own cache file
  // and its own retriever: VLAD learns its vocabulary on its index).
  const std::vector<IndexLevelFile> files = IndexLevelFiles(
      map, config, impl.options.index, *impl.detector, *impl.retriever, index_path);
  impl.index_loaded = true;
  for (std::size_t l = 0; l < files.size(); ++l) {
    IndexLevel level;
    if (l == 0) {
      level.retriever = impl.retriever.get();
    } else {
      Config block = config.Block("retriever");
      level.own_retriever = GlobalDescriptorRegistry().Create(block);
      level.retriever = level.own_retriever.get();
    }
    const auto& [level_options, signature, path] = files[l];
    bool loaded = false;
    if (!path.empty() && std::filesystem::exists(path)) {
      try {
        level.index = PatchIndex::Load(path, map, level_options, level.retriever, signature);
        loaded = true;
      } catch (const std::exception& e) {
        // Built for another map or configuration, by another glvl version, or damaged: the file
        // is a cache, so it is rebuilt below and overwritten, and the reason kept for the caller.
        impl.index_rebuild_reason += (impl.index_rebuild_reason.empty() ? "" : "; ") +
                                     std::string(e.what());
      }
    }
    if (!loaded) {
      level.index = PatchIndex::Build(map, level_options, *impl.detector, level.retriever,
                                      signature, progress);
      if (!path.empty()) {
        // Saved, then used as a loaded index is: its local features and whole global
        // descriptors read from the file when needed, so that a run that builds a region's
        // index holds no more than one that loads it.
        level.index.Save(path, *level.retriever);
        level.index = PatchIndex::Load(path, map, level_options, level.retriever, signature);
      }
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

FixEvidence Localizer::Impl::Evidence(const FrameSetup& setup, const Attempt& best,
                                      const cv::Matx33d& H, const cv::Point2d& centre_index,
                                      double frame_mpp,
                                      const std::vector<Sighting>& sightings) const {
  FixEvidence evidence;
  const PatchIndex& index = setup.level->index;
  const double s = index.geometry().scale();
  const double patch_area = index.entries()[best.candidate_patch].patch.window.area() / (s * s);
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

Attempt Localizer::Impl::MatchScales(const FrameSetup& setup, const FrameMeta& meta,
                                     int* candidates_tried,
                                     std::vector<Sighting>* sightings) const {
  Attempt best;
  std::string first_reason;
  int failure_inliers = -2;
  for (double resize : setup.resizes) {
    int tried = 0;
    Attempt attempt = MatchScale(setup, resize, meta, &tried);
    *candidates_tried += tried;
    sightings->insert(sightings->end(), attempt.sightings.begin(), attempt.sightings.end());
    if (!attempt.success && attempt.failure_inliers > failure_inliers) {
      failure_inliers = attempt.failure_inliers;
      first_reason = attempt.reason;
    }
    if (attempt.success &&
        (!best.success || attempt.homography.num_inliers > best.homography.num_inliers)) {
      best = std::move(attempt);
      if (options.early_exit_inliers > 0 &&
          best.homography.num_inliers >= options.early_exit_inliers) {
        break;
      }
    }
  }
  if (!best.success) {
    best.reason = first_reason.empty() ? "no acceptable homography at any scale" : first_reason;
  }
  return best;
}

namespace {

// Refines *H (frame -> index pixels) on `best`'s inliers, and returns the 68% radius in metres
// (`res` metres per index pixel) of its covariance propagated to the frame centre
// (RadialGaussianQuantile: trace = 2 sigma^2 for an isotropic error); without a covariance, of
// the residual RMS over the inliers' degrees of freedom.
double RefineAndPropagate(const Attempt& best, const cv::Point2d& centre, double res,
                          const RefinementOptions& options, cv::Matx33d* H) {
  const RefinementReport refined =
      RefineHomography(best.source, best.target, best.homography.inlier_mask, *H, options);
  if (refined.success) *H = refined.target_from_source;
  const double radial_68 = RadialGaussianQuantile(kOneSigmaProbability);
  if (refined.success && refined.has_covariance) {
    const cv::Matx22d cov = MapPointCovariance(*H, refined.covariance, centre);
    return radial_68 / std::sqrt(2.0) * std::sqrt(std::max(0.0, cov(0, 0) + cov(1, 1))) * res;
  }
  const double rms = refined.success ? refined.final_rms_px : 1.0;
  return radial_68 * rms * res / std::sqrt(std::max(1, best.homography.num_inliers - 4));
}

}  // namespace

Fix Localizer::Localize(const cv::Mat& image, const FrameInput& frame) const {
  const Impl& impl = *impl_;
  Timer timer;
  Fix fix;
  const auto fail = [&](const std::string& reason) { return fix.Fail(reason, timer.Seconds()); };
  const FrameSetup setup = impl.Setup(image, frame);
  if (!setup.failure.empty()) return fail(setup.failure);
  const cv::Point2d& centre = setup.centre;
  std::vector<Sighting> sightings;  // of every scale
  const Attempt best = impl.MatchScales(setup, frame.meta, &fix.candidates_tried, &sightings);
  if (!best.success) return fail(best.reason);
  const IndexLevel& level = *setup.level;
  const double res = level.index.resolution_m();
  cv::Matx33d H = best.homography.target_from_source;
  const double s_cov_m = RefineAndPropagate(best, centre, res, impl.options.refinement, &H);
  const cv::Point2d centre_index = ApplyHomography(H, centre);
  if (!std::isfinite(centre_index.x) || !std::isfinite(centre_index.y)) {
    return fail("the homography sends the frame centre to infinity");
  }
  fix.map_from_frame = level.index.geometry().MapFromIndexMatrix() * H;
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

std::vector<Candidate> Localizer::Retrieve(const cv::Mat& image, const FrameInput& frame,
                                           int k) const {
  const FrameSetup setup = impl_->Setup(image, frame);
  if (!setup.failure.empty()) return {};
  return setup.level->index.TopK(impl_->Query(setup), k, setup.allowed);
}

cv::Mat Localizer::Describe(const cv::Mat& image, const FrameInput& frame) const {
  const FrameSetup setup = impl_->Setup(image, frame);
  return setup.failure.empty() ? impl_->Query(setup) : cv::Mat();
}

}  // namespace glvl
