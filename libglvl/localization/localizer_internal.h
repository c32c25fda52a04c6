// The Localizer's internals, shared by localizer.cc (set-up, the pipeline, the evidence) and
// frame_matching.cc (the frame's features, candidates, homographies). Not installed: nothing
// outside libglvl/localization includes it.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/localizer.h"

namespace glvl {

// One level of the patch index, with the retriever that describes frames for it (a learned
// vocabulary, VLAD's, belongs to one index).
struct IndexLevel {
  PatchIndex index;
  GlobalDescriptor* retriever = nullptr;
  std::unique_ptr<GlobalDescriptor> own_retriever;  // the fine level's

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

// The local features of the patches tried at one scale, each taken from the index once (gathered
// from its cells, decoded, read from the file of a loaded index) however many turns and matchers
// try it: with screening, the same patches come back for every turn.
class PatchFeatureCache {
 public:
  explicit PatchFeatureCache(const PatchIndex& index) : index_(index) {}
  const Features& Get(int patch) {
    auto found = features_.find(patch);
    if (found == features_.end()) {
      found = features_.emplace(patch, index_.PatchFeatures(patch)).first;
    }
    return found->second;
  }

 private:
  const PatchIndex& index_;
  std::map<int, Features> features_;
};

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

// The frame prepared at one scale (`resize`) for each turn asked, in order; the first turn's scaled
// image serves the others. Reserved for every turn of the setup, so references stay valid.
struct TurnFrames {
  double resize = 1;
  std::vector<PreparedFrame> frames;
};

// One (turn, candidate) pair matched with the screen's matcher, and its rank: its inliers, -1
// for an implausible homography.
struct ScreenedPair {
  std::size_t turn = 0;  // index in FrameSetup::rotations (and TurnFrames::frames)
  Candidate candidate;
  int score = 0;
  Attempt screened;
};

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
  // The retrieval query: the frame's global descriptor at its first scale hypothesis and rotation
  // (Localizer::Retrieve and Describe).
  cv::Mat Query(const FrameSetup& setup) const {
    return Prepare(setup, setup.resizes.front(), setup.rotations.front()).descriptor;
  }
  // The frame against one candidate patch with `with` (its features from `patches`, a cache of
  // the frame's level): matches, robust homography and the plausibility checks (scale against
  // altitude, heading against the prior). With `max_features` > 0, only that many of each side's
  // strongest features.
  Attempt TryCandidate(const Matcher& with, const FrameSetup& setup, const PreparedFrame& prepared,
                       const Candidate& candidate, const FrameMeta& meta,
                       PatchFeatureCache* patches, int max_features = 0) const;
  // Why homography `h` (frame -> index pixels) of the frame at `prepared` cannot be a view of the
  // ground: it stretches the frame, or its scale, turn or heading disagrees with what is known;
  // empty when it is plausible.
  std::string Implausibility(const FrameSetup& setup, const PreparedFrame& prepared,
                             const FrameMeta& meta, const cv::Matx33d& h) const;
  // The frame at one scale and turn against its top-K candidates with the matcher, the best by
  // inliers; stops early on a strong one.
  Attempt Match(const Matcher& with, const FrameSetup& setup, const PreparedFrame& prepared,
                const FrameMeta& meta, PatchFeatureCache* patches) const;
  // The best attempt at one scale: with screening (options.screen_keep > 0), every turn's
  // candidates screened, the best kept for the matcher; otherwise the turns in order, each a
  // fallback of the one before. Counts the patches matched in *candidates_tried.
  Attempt MatchScale(const FrameSetup& setup, double resize, const FrameMeta& meta,
                     int* candidates_tried) const;
  // The frame at the next turn, `rotation` degrees, kept in *turns.
  const PreparedFrame& PrepareTurn(const FrameSetup& setup, double rotation,
                                   TurnFrames* turns) const;
  // Without screening: the turns in order, each a fallback of the ones before; the first turn's
  // failure is the one reported.
  Attempt MatchTurns(const FrameSetup& setup, const FrameMeta& meta, TurnFrames* turns,
                     PatchFeatureCache* patches, int* candidates_tried) const;
  // Screening: every candidate of each turn in [begin, end) with the screen's matcher, best
  // first (ties in retrieval order). Their sightings go to *sightings; a turn with too few
  // features sets *reason when it is empty.
  std::vector<ScreenedPair> Screen(const FrameSetup& setup, const FrameMeta& meta,
                                   std::size_t begin, std::size_t end, TurnFrames* turns,
                                   PatchFeatureCache* patches, int* candidates_tried,
                                   std::vector<Sighting>* sightings, std::string* reason) const;
  // The kept screened pairs with the matcher proper, the best by inliers; stops early on a
  // strong one. A pair whose screen turned the frame is matched upright.
  Attempt MatchScreened(const FrameSetup& setup, const FrameMeta& meta,
                        const std::vector<ScreenedPair>& kept, const TurnFrames& turns,
                        PatchFeatureCache* patches) const;
  // The best attempt over the setup's scales (the most inliers; stops early on a strong one),
  // with every scale's sightings appended to *sightings and the patches matched counted in
  // *candidates_tried. Without a success, its reason is the scale's whose best failure had the
  // most inliers (the first scale's on ties).
  Attempt MatchScales(const FrameSetup& setup, const FrameMeta& meta, int* candidates_tried,
                      std::vector<Sighting>* sightings) const;
  // The evidence of the chosen attempt `best`, refined to H (frame -> index pixels), which puts
  // the frame centre at `centre_index` with `frame_mpp` metres per frame pixel, against every fit
  // of the frame (`sightings`).
  FixEvidence Evidence(const FrameSetup& setup, const Attempt& best, const cv::Matx33d& H,
                       const cv::Point2d& centre_index, double frame_mpp,
                       const std::vector<Sighting>& sightings) const;
};

}  // namespace glvl
