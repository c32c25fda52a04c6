// Localizer: the two-stage GLVL pipeline for one map.
//
//   retrieve -> match -> robust homography -> Ceres refinement -> georeference -> Fix
//
// For each frame: (1) the frame is scaled so its ground resolution matches the index's (from
// altitude and focal length when known; otherwise a search over frame resolutions); (2) its
// local features (rotation invariant) and global descriptor are computed; (3) the top-K patches
// by global descriptor are matched in turn, each with a MAGSAC++ homography, stopping early on a
// strong one; (4) the best by inliers is refined with Ceres, its covariance propagated to the
// frame centre; (5) the frame centre is mapped into the map and through its georeference to
// WGS 84; the heading is the mapped direction of the frame's up edge.
//
//   Config config = Preset("sift");               // or Config::Load(...), merged on a preset
//   Localizer localizer(GeoMap::Open("ortho.tif"), config);
//   Fix fix = localizer.Localize(image, frame);
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/estimators/homography.h"
#include "libglvl/estimators/homography_refinement.h"
#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/localization/fix.h"
#include "libglvl/localization/integrity.h"
#include "libglvl/retrieval/global_descriptor.h"
#include "libglvl/retrieval/patch_index.h"
#include "libglvl/util/config.h"
#include "libglvl/util/progress.h"

namespace glvl {

struct LocalizerOptions {
  // Patches matched per frame, best retrieval score first (exhaustive retrieval matches all).
  int top_k = 5;
  // Stop matching further candidates once one gives this many inliers. 0 matches all top_k.
  int early_exit_inliers = 60;
  // Without altitude or camera, frame resolutions tried, in metres per pixel: from
  // scale_search_min_mpp to scale_search_max_mpp in steps of scale_search_step (a factor > 1).
  // The default range covers a 4000 px photo from 20 m (0.01 m/px) to a frame from 1 km.
  double scale_search_min_mpp = 0.01;
  double scale_search_max_mpp = 2.0;
  double scale_search_step = 2.0;
  // With a known altitude, reject a homography whose ground scale differs from the expected one
  // by more than this factor (1.5: from 1/1.5 to 1.5 times). 0 disables the check.
  double scale_tolerance = 1.5;
  // Detectors and retrievers that are not rotation invariant (RotationInvariant(), the dnn
  // plugin) see the frame turned towards the map's up: by its known heading (FrameMeta::yaw_deg)
  // first, then, when that gives no fix at a scale, by the heading plus 180 degrees (a DJI gimbal
  // yaw can read the reverse; when the step divides 180); without a heading, by every multiple of
  // the step from 0 until one gives a fix. In degrees, dividing 360; 0 tries only the heading (or
  // the frame as it is). Unused when both are rotation invariant (SIFT, ORB, VLAD).
  double rotation_step_deg = 45;
  // With a known heading (FrameMeta::yaw_deg), reject a homography whose heading differs by more
  // than this. 0 (the default) disables the check: the detectors are rotation invariant, and a
  // DJI GimbalYawDegree can be 180 degrees off the image (brighton's return leg is).
  double heading_tolerance_deg = 0;
  // For a detector that is not rotation invariant, reject a homography that turns the frame more
  // than this from the turn it was matched at: such a detector (XFeat) finds the same points only
  // within 20-30 degrees of upright, so a fit far outside that is made of chance matches. Also
  // ranks the screened pairs (an implausible one last). In (0, 180]; 180 disables the check.
  double turn_tolerance_deg = 30;
  // Reject a homography whose local stretch at the frame centre, the ratio of the singular values
  // of its Jacobian there, exceeds this: a nadir view of flat ground gives about 1, a camera
  // tilted t from nadir 1 / cos(t) (1.2: 34 degrees). A fit to chance matches is usually
  // stretched far more (1.2-2.1 for the wrong cross-date fixes of the benchmark, at most 1.15 for
  // the right ones). >= 1; 0 disables the check.
  double max_anisotropy = 1.2;
  // Uncertainty model: sigma_m = sqrt((uncertainty_scale * s_cov)^2 + (uncertainty_floor_px *
  // r)^2 + a^2), with s_cov the 68% radius in metres of the propagated covariance at the frame
  // centre, r the index resolution (m/px) and a the map's accuracy (integrity.map_accuracy_m).
  // The floor is in index pixels because what the covariance does not know (keypoint
  // localisation limits, resampling of frame and map) scales with the pixels matched, not with
  // metres. Scale and floor are calibrated on the benchmark's same-source scenes (exact truth,
  // map accuracy 0) so that about 68% of their errors fall within sigma_m (bench/results/,
  // "Integrity"); the map accuracy carries the cross-date and real-frame error.
  double uncertainty_scale = 1.2;
  double uncertainty_floor_px = 0.26;
  // Frames larger than this (pixels, longest side) after scale normalisation are shrunk first.
  int max_frame_size = 1600;
  // Gaussian blur (sigma, in index pixels) of the frame after scaling to the index resolution,
  // before detection and description; 0 (the default) leaves it sharp. A map coarser than the
  // index (enlarged by index.upsample) is smoother than a frame scaled to the same resolution,
  // and a detector without a scale space (XFeat) then finds more of the same points on both.
  double frame_blur_px = 0;

  // Screening before the matcher (config block `screen`). A learned matcher (LightGlue) costs
  // 0.1-0.3 s a pair on 2 cores, so matching it against every candidate patch of every turn of
  // the frame is slow. With screen_keep > 0, every (turn, candidate) pair is first matched with
  // the screen's cheap matcher (`screen.matcher`, default mutual nearest neighbours) and a
  // homography fitted; only the screen_keep pairs with the most inliers (ties: retrieval order)
  // go to the matcher proper. Without a heading this is the coarse-to-fine rotation search: all
  // rotation_step_deg turns are screened, the matcher proper sees the promising ones. 0 (the
  // default): no screening, every candidate goes to the matcher, turns in order as fallbacks.
  int screen_keep = 0;
  // Features of each side that the screen matches, the strongest first (`screen.max_features`);
  // 0 (the default): all. Mutual nearest neighbours of 2000 x 2000 XFeat features and their
  // homography take about 35 ms a pair.
  int screen_max_features = 0;
  // A kept pair whose screened homography turns the frame more than this many degrees away from
  // the turn it was screened at is matched at that homography's turn instead
  // (`screen.refine_turn_deg`): learned features tolerate 20-30 degrees, so the search's 45-degree
  // steps find the turn and this puts the frame upright. 0: never. Only for a detector that is
  // not rotation invariant.
  double screen_refine_turn_deg = 10;

  IndexOptions index;
  RansacOptions ransac;
  RefinementOptions refinement;
  IntegrityOptions integrity;

  bool IsValid(std::string* error) const;
  // Reads `localizer`, `index`, `ransac`, `refinement`, `integrity`, `map` and `screen` (its
  // `keep`; the Localizer reads its `matcher`) blocks of a full config.
  static LocalizerOptions FromConfig(Config& config);
};
// The `localizer` block's fields (libglvl/util/options.h).
void Bind(Config& block, LocalizerOptions* o);

// What is known about one frame besides its pixels.
struct FrameInput {
  std::string name;              // for messages
  std::optional<Camera> camera;  // intrinsics (resized to the image automatically)
  FrameMeta meta;                // altitude, heading, ... when the flight controller has them
  // A search near a trusted prediction (the tracker's, Tracker): the position prior is tight and
  // the heading (meta.yaw_deg) right to a few degrees, so the frame is matched at that heading
  // only (no reverse, no rotation search) and each candidate of the prior's circle with the
  // screen's cheap matcher (mutual nearest neighbours over all the features; the matcher proper
  // without a screen) rather than screened for the matcher proper. On the benchmark's cross-date
  // flights, 0.07 s a frame instead of 0.5-1 s, and more fixes: with no far-off patch to confuse
  // the frame with, the plain nearest neighbours suffice. Meant for a tight prior (tens of
  // metres).
  bool local_search = false;
};

// Where a frame is on the map and how it is turned, from its frame -> map homography.
struct FramePose {
  LatLon position;         // the ground point at the frame centre, WGS 84
  double heading_deg = 0;  // the direction of the frame's up edge, clockwise from north, [0, 360)
};
// The pose of a frame whose (undistorted) pixels go to `map` pixels by `map_from_frame`, at the
// frame pixel `centre` (PrincipalPoint()). What a Fix reports, from Fix::map_from_frame.
FramePose MapFramePose(const GeoMap& map, const cv::Matx33d& map_from_frame,
                       const cv::Point2d& centre);
// The inverse for a camera looking straight down: the frame -> map homography of a frame whose
// pixel `centre` sees `pose.position`, its up edge pointing `pose.heading_deg`, each frame pixel
// covering `frame_mpp` metres on the ground (altitude over focal length). MapFramePose() of it
// gives `pose` back. What a track starts from when it has a position prior but no map fix yet.
cv::Matx33d NadirMapFromFrame(const GeoMap& map, const FramePose& pose, double frame_mpp,
                              const cv::Point2d& centre);
// The intrinsics of a frame of `size` px: FrameInput::camera resized to it, else one from the EXIF
// 35 mm focal length (FrameMeta::focal_35mm), else none. Throws std::invalid_argument when the
// camera's aspect ratio is not the image's.
std::optional<Camera> FrameCamera(const FrameInput& frame, const cv::Size& size);
// The frame centre the localizer reports: the principal point of `camera` resized to `size`, or
// the image centre without one. Throws std::invalid_argument when the aspect ratios differ.
cv::Point2d PrincipalPoint(const std::optional<Camera>& camera, const cv::Size& size);

// What a full config makes of a Localizer before it sees a map: the plugins, each config block
// given to its registry, and the options, every block read and checked. Unknown keys anywhere are
// refused with std::invalid_argument naming the file and key, but for `preset` (the name the
// config was resolved from) and `tracking` (the flight runner's, TrackingOptions). The Localizer's
// constructor starts with it; checking a config file needs no more.
struct LocalizerComponents {
  std::unique_ptr<Detector> detector;
  std::unique_ptr<Matcher> matcher;
  // The screen's matcher (`screen.matcher`, mutual nearest neighbours without a ratio test unless
  // the config names another), when options.screen_keep > 0.
  std::unique_ptr<Matcher> screen_matcher;
  std::unique_ptr<GlobalDescriptor> retriever;  // the main index level's
  LocalizerOptions options;

  // Reads `config`, writing every default into it (Config::Read()).
  static LocalizerComponents FromConfig(Config& config);
};

// One level of a Localizer's patch index (IndexOptions::Levels): its options, the signature it
// is keyed by and its file: `index_path` for the main level, "<index>-fine.idx" for the fine one
// (empty paths when `index_path` is). What a Localizer loads or builds, and what a sharded build
// (`glvl-localize index --shard`) must build for it to load.
struct IndexLevelFile {
  IndexOptions options;
  std::string signature;
  std::string path;
};
// `config` (resolved: LocalizerComponents::FromConfig() has read it) names the detector and
// retriever blocks the signature holds; `index` the options.
std::vector<IndexLevelFile> IndexLevelFiles(const GeoMap& map, const Config& config,
                                            const IndexOptions& index, const Detector& detector,
                                            const GlobalDescriptor& retriever,
                                            const std::string& index_path);

class Localizer {
 public:
  // Builds the localizer for `map` from a full config (detector, matcher, retriever blocks and
  // the option blocks of LocalizerOptions::FromConfig). Unknown keys anywhere are errors, but
  // for the `tracking` block, which the flight runner reads (TrackingOptions, libglvl/tracking).
  // When `index_path` is given, the patch index is loaded from it if it exists and matches the
  // map and config, and otherwise (another map or config, another format version, a damaged
  // file) built and saved there, replacing the file, and then read from it as a loaded one is.
  // Reads a copy of `config`: the resolved one is config(). Needs the plugins registered
  // (RegisterBuiltinPlugins()).
  Localizer(const GeoMap& map, const Config& config, const std::string& index_path = "",
            const ProgressCallback& progress = {});
  ~Localizer();

  // Localizes one frame (8-bit gray or BGR). Never throws for a bad frame: a blank, unreadable or
  // unmatched frame gives success = false with a reason. Thread-safe.
  Fix Localize(const cv::Mat& image, const FrameInput& frame) const;

  // The retrieval stage alone: the `k` best patches for the frame (at its first scale
  // hypothesis), best first; empty for a frame Localize() would reject before matching. For
  // measuring retrieval recall.
  std::vector<Candidate> Retrieve(const cv::Mat& image, const FrameInput& frame, int k) const;
  // The frame's global descriptor, as Retrieve() ranks the patches by it (at its first scale
  // hypothesis); empty where Retrieve() returns none. For studying retrieval offline
  // (glvl-bench --dump-retrieval).
  cv::Mat Describe(const cv::Mat& image, const FrameInput& frame) const;

  const GeoMap& map() const;
  // The patch index, and its fine level when the index options have one (else null).
  const PatchIndex& index() const;
  const PatchIndex* fine_index() const;
  const LocalizerOptions& options() const;
  // The fully resolved config, every default filled in, as the run used it.
  const Config& config() const;
  // True when the index was loaded from `index_path` rather than built.
  bool index_loaded() const;
  // Why an existing index file was not loaded but rebuilt and replaced (it was made for another
  // map or config, by another format version, or is damaged); empty when none was.
  const std::string& index_rebuild_reason() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
