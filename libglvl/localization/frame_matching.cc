// The Localizer's matching stages (localizer_internal.h): the frame set up, prepared at a scale
// and turn, matched against its candidates, the best attempt per scale.
#include <algorithm>
#include <cmath>
#include <optional>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "libglvl/georef/geodesy.h"
#include "libglvl/localization/localizer_internal.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {
namespace {

double AngleDifference(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

// One flag per patch of `level`: its footprint reaches into the circle of the frame's position
// prior (its centre closer than the prior's radius plus the patch's own reach).
std::vector<char> PriorPatches(const IndexLevel& level, const FrameMeta& meta) {
  const LatLon prior{*meta.prior_lat, *meta.prior_lon};
  const std::vector<PatchIndex::Entry>& entries = level.index.entries();
  const std::vector<double>& reach = level.PatchReach();
  // A box in degrees around the prior that holds every point within the radius plus the largest
  // reach (the meridian's smallest radius of curvature, 6,335 km, bounds both degree lengths from
  // below), so that a region's patches far from the prior cost a comparison, not a geodesic:
  // a frame's time stays flat with the map's size.
  if (entries.empty()) return {};
  const double far_m = *meta.prior_radius_m + *std::max_element(reach.begin(), reach.end());
  const double dlat = far_m / 6335439.0 * 180 / CV_PI;
  const double widest = std::abs(prior.lat) + dlat;
  const double dlon = widest < 89 ? dlat / std::cos(widest * CV_PI / 180) : 360;
  std::vector<char> allowed(entries.size(), 0);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const LatLon& centre = entries[i].patch.centre;
    if (std::abs(centre.lat - prior.lat) > dlat) continue;
    if (std::abs(AngleDifference(centre.lon, prior.lon)) > dlon) continue;
    allowed[i] = GeodesicDistance(prior, centre) <= *meta.prior_radius_m + reach[i];
  }
  return allowed;
}

}  // namespace

namespace {

// The frame's gray image in *gray, or why it cannot be matched.
std::string FrameGray(const cv::Mat& image, cv::Mat* gray) {
  if (image.empty()) return "empty image";
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return "expected an 8-bit gray or BGR image";
  }
  *gray = image;
  if (image.channels() == 3) cv::cvtColor(image, *gray, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(*gray, mean, stddev);
  if (stddev[0] < 2.0) return "blank frame: no texture to match";
  return "";
}

// The resize factors towards the index resolution (`index_mpp`) of the frame resolutions
// `hypotheses` (m/px) for a frame whose longer side is `longest` px: at most 1 (never enlarged),
// within max_frame_size and at least 32 px, each once.
std::vector<double> Resizes(const std::vector<double>& hypotheses, double index_mpp,
                            double longest, const LocalizerOptions& options) {
  std::vector<double> resizes;
  for (double mpp : hypotheses) {
    double resize = std::min(1.0, mpp / index_mpp);
    resize = std::max(std::min(resize, options.max_frame_size / longest), 32.0 / longest);
    // Every hypothesis finer than the index resolution clamps to the same factor: try it once.
    if (std::find(resizes.begin(), resizes.end(), resize) == resizes.end()) {
      resizes.push_back(resize);
    }
  }
  return resizes;
}

// setup->rotations (and searched, local): the turns that put the frame at the map's up.
void SetRotations(bool invariant, const FrameInput& frame, double map_up_deg,
                  const LocalizerOptions& options, FrameSetup* setup) {
  // Turning the content clockwise by the heading puts north up; less the map's up azimuth, the
  // map's up.
  const std::optional<double>& yaw = frame.meta.yaw_deg;
  const double first = invariant || !yaw ? 0 : std::fmod(*yaw - map_up_deg + 720, 360);
  setup->rotations = {first};
  if (!invariant && options.rotation_step_deg > 0) {
    const int steps = static_cast<int>(std::lround(360 / options.rotation_step_deg));
    // With a heading only its opposite is a fallback: a compass is not 45 degrees off, but a
    // DJI gimbal yaw can read the reverse of the image's up. Without one, every step.
    std::vector<int> order;
    if (yaw) {
      if (steps % 2 == 0) order.push_back(steps / 2);
    } else {
      for (int i = 1; i < steps; ++i) order.push_back(i);
    }
    for (int i : order) {
      setup->rotations.push_back(std::fmod(first + i * options.rotation_step_deg, 360.0));
    }
    if (!yaw) setup->searched = setup->rotations.size();
  }
  if (frame.local_search) {  // the tracker's heading: no reverse, no search
    setup->local = true;
    setup->rotations.resize(1);
    setup->searched = 1;
  }
}

}  // namespace

FrameSetup Localizer::Impl::Setup(const cv::Mat& image, const FrameInput& frame) const {
  FrameSetup setup;
  setup.failure = FrameGray(image, &setup.gray);
  if (!setup.failure.empty()) return setup;
  const cv::Mat& gray = setup.gray;
  try {
    setup.camera = FrameCamera(frame, gray.size());
  } catch (const std::invalid_argument& e) {
    setup.failure = e.what();
    return setup;
  }
  setup.centre = PrincipalPoint(setup.camera, gray.size());
  // Frame ground resolutions to try.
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
  setup.resizes = Resizes(hypotheses, setup.level->index.resolution_m(),
                          std::max(gray.cols, gray.rows), options);
  SetRotations(detector->RotationInvariant() && retriever->RotationInvariant(), frame, map_up_deg,
               options, &setup);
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

std::string Localizer::Impl::Implausibility(const FrameSetup& setup,
                                            const PreparedFrame& prepared, const FrameMeta& meta,
                                            const cv::Matx33d& h) const {
  if (options.max_anisotropy > 0) {
    const double anisotropy = HomographyAnisotropy(h, setup.centre);
    if (anisotropy > options.max_anisotropy) {
      return GLVL_MESSAGE("the homography stretches the frame "
                          << anisotropy << " times more one way than the other (more than "
                          << "max_anisotropy " << options.max_anisotropy
                          << "): not a view of flat ground");
    }
  }
  if (setup.expected_mpp && options.scale_tolerance > 0) {
    const double mpp = HomographyScale(h, setup.centre) * setup.level->index.resolution_m();
    const double ratio = mpp / *setup.expected_mpp;
    if (ratio > options.scale_tolerance || ratio < 1 / options.scale_tolerance) {
      return GLVL_MESSAGE("scale " << mpp << " m/px, expected " << *setup.expected_mpp
                                   << " from altitude and focal length");
    }
  }
  if (!detector->RotationInvariant() && options.turn_tolerance_deg < 180) {
    const double turn = ImageRotationDeg(h, setup.centre);
    if (std::abs(AngleDifference(turn, prepared.rotation_deg)) > options.turn_tolerance_deg) {
      return GLVL_MESSAGE("the homography turns the frame "
                          << turn << " deg, matched at a turn of " << prepared.rotation_deg
                          << " deg (more than turn_tolerance_deg " << options.turn_tolerance_deg
                          << ")");
    }
  }
  if (meta.yaw_deg && options.heading_tolerance_deg > 0) {
    const double heading = ImageRotationDeg(h, setup.centre);
    if (std::abs(AngleDifference(heading, *meta.yaw_deg)) > options.heading_tolerance_deg) {
      return GLVL_MESSAGE("heading " << heading << " deg, the prior is " << *meta.yaw_deg);
    }
  }
  return "";
}

Attempt Localizer::Impl::TryCandidate(const Matcher& with, const FrameSetup& setup,
                                       const PreparedFrame& prepared, const Candidate& candidate,
                                       const FrameMeta& meta, PatchFeatureCache* patches,
                                       int max_features) const {
  Attempt attempt;
  attempt.candidate_patch = candidate.patch;
  attempt.retrieval_score = candidate.score;
  attempt.candidates_tried = 1;
  const PatchIndex& index = setup.level->index;
  const Features& features = patches->Get(candidate.patch);
  const int min_inliers = options.ransac.min_inliers;
  if (features.empty()) {
    attempt.reason = "the patch has no features";
    attempt.homography.num_inliers = -1;  // never the best failure to report
    return attempt;
  }
  const auto first = [max_features](const Features& features) {
    return max_features > 0 ? FirstFeatures(features, max_features) : features;
  };
  const std::vector<cv::DMatch> matches = max_features > 0
                                              ? with.Match(first(prepared.features),
                                                           first(features))
                                              : with.Match(prepared.features, features);
  for (const cv::DMatch& match : matches) {
    attempt.source.push_back(prepared.points[match.queryIdx]);
    attempt.target.push_back(index.geometry().IndexFromMap(features.keypoints[match.trainIdx].pt));
  }
  attempt.matches = static_cast<int>(matches.size());
  HomographyReport& report = attempt.homography;
  if (attempt.matches < min_inliers) {
    report.reason = GLVL_MESSAGE("only " << matches.size() << " matches, need " << min_inliers);
  } else {
    report = EstimateHomography(attempt.source, attempt.target, options.ransac);
  }
  if (report.success) {
    const std::string implausible =
        Implausibility(setup, prepared, meta, report.target_from_source);
    if (!implausible.empty()) {
      report.success = false;
      attempt.implausible = true;
      report.reason = implausible;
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
                               const PreparedFrame& prepared, const FrameMeta& meta,
                               PatchFeatureCache* patches) const {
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
    KeepBetter(TryCandidate(with, setup, prepared, candidate, meta, patches), &best);
    if (best.success && options.early_exit_inliers > 0 &&
        best.homography.num_inliers >= options.early_exit_inliers) {
      break;
    }
  }
  return best;
}

const PreparedFrame& Localizer::Impl::PrepareTurn(const FrameSetup& setup, double rotation,
                                                   TurnFrames* turns) const {
  GLVL_CHECK(turns->frames.size() < turns->frames.capacity());  // references stay valid
  turns->frames.push_back(Prepare(setup, turns->resize, rotation,
                                  turns->frames.empty() ? nullptr : &turns->frames.front()));
  return turns->frames.back();
}

Attempt Localizer::Impl::MatchTurns(const FrameSetup& setup, const FrameMeta& meta,
                                    TurnFrames* turns, PatchFeatureCache* patches,
                                    int* candidates_tried) const {
  // A local search matches with the screen's cheap matcher, over all the features (there is no
  // far-off patch for it to confuse the frame with).
  const Matcher& with = setup.local && screen_matcher ? *screen_matcher : *matcher;
  Attempt first;
  for (double rotation : setup.rotations) {
    Attempt attempt = Match(with, setup, PrepareTurn(setup, rotation, turns), meta, patches);
    *candidates_tried += attempt.candidates_tried;
    if (attempt.success) return attempt;
    if (turns->frames.size() == 1) first = std::move(attempt);
  }
  return first;
}

std::vector<ScreenedPair> Localizer::Impl::Screen(const FrameSetup& setup, const FrameMeta& meta,
                                                  std::size_t begin, std::size_t end,
                                                  TurnFrames* turns, PatchFeatureCache* patches,
                                                  int* candidates_tried,
                                                  std::vector<Sighting>* sightings,
                                                  std::string* reason) const {
  const int min_inliers = options.ransac.min_inliers;
  std::vector<ScreenedPair> pairs;
  for (std::size_t turn = begin; turn < end; ++turn) {
    const PreparedFrame& prepared = PrepareTurn(setup, setup.rotations[turn], turns);
    if (static_cast<int>(prepared.features.size()) < min_inliers) {
      if (reason->empty()) {
        *reason = GLVL_MESSAGE("only " << prepared.features.size()
                                       << " features in the frame, need " << min_inliers);
      }
      continue;
    }
    for (const Candidate& candidate :
         setup.level->index.TopK(prepared.descriptor, options.top_k, setup.allowed)) {
      Attempt screened = TryCandidate(*screen_matcher, setup, prepared, candidate, meta, patches,
                                      options.screen_max_features);
      ++*candidates_tried;
      sightings->insert(sightings->end(), screened.sightings.begin(), screened.sightings.end());
      screened.sightings.clear();
      const int score = screened.implausible ? -1 : screened.homography.num_inliers;
      pairs.push_back({turn, candidate, score, std::move(screened)});
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const ScreenedPair& a, const ScreenedPair& b) { return a.score > b.score; });
  return pairs;
}

Attempt Localizer::Impl::MatchScreened(const FrameSetup& setup, const FrameMeta& meta,
                                       const std::vector<ScreenedPair>& kept,
                                       const TurnFrames& turns,
                                       PatchFeatureCache* patches) const {
  Attempt group;
  for (const ScreenedPair& pair : kept) {
    // Upright by the screen's homography when it turns the frame away from the screened turn.
    const PreparedFrame* prepared = &turns.frames[pair.turn];
    std::optional<PreparedFrame> upright;
    const Attempt& screened = pair.screened;
    if (screened.success && options.screen_refine_turn_deg > 0 &&
        !(detector->RotationInvariant() && retriever->RotationInvariant())) {
      const double turn = std::fmod(
          ImageRotationDeg(screened.homography.target_from_source, setup.centre) + 720, 360);
      if (std::abs(AngleDifference(turn, setup.rotations[pair.turn])) >
          options.screen_refine_turn_deg) {
        upright = Prepare(setup, turns.resize, turn, &turns.frames.front());
        prepared = &*upright;
      }
    }
    KeepBetter(TryCandidate(*matcher, setup, *prepared, pair.candidate, meta, patches), &group);
    if (group.success && options.early_exit_inliers > 0 &&
        group.homography.num_inliers >= options.early_exit_inliers) {
      break;
    }
  }
  return group;
}

Attempt Localizer::Impl::MatchScale(const FrameSetup& setup, double resize, const FrameMeta& meta,
                                    int* candidates_tried) const {
  TurnFrames turns;
  turns.resize = resize;
  turns.frames.reserve(setup.rotations.size());
  PatchFeatureCache patches(setup.level->index);
  if (options.screen_keep == 0 || setup.local) {
    // The turns in order: a further turn only when the ones before gave no fix.
    return MatchTurns(setup, meta, &turns, &patches, candidates_tried);
  }
  // Screening, a group of turns at a time (the searched turns, then each fallback): every
  // (turn, candidate) pair with the cheap matcher, ranked by its inliers (an implausible
  // homography last, ties in retrieval order). The best go to the matcher, unless the best
  // screen is strong already (early_exit_inliers): then it is the attempt.
  Attempt best;
  std::vector<Sighting> screened_sightings;  // of every screened pair, joined to the result
  const auto with_screened = [&screened_sightings](Attempt attempt) {
    attempt.sightings.insert(attempt.sightings.end(), screened_sightings.begin(),
                             screened_sightings.end());
    return attempt;
  };
  for (std::size_t begin = 0; begin < setup.rotations.size() && !best.success;) {
    const std::size_t end = begin == 0 ? setup.searched : begin + 1;
    std::vector<ScreenedPair> pairs = Screen(setup, meta, begin, end, &turns, &patches,
                                             candidates_tried, &screened_sightings, &best.reason);
    begin = end;
    if (pairs.empty()) {
      if (best.reason.empty()) best.reason = "the map has no patch with data";
      continue;
    }
    Attempt& strongest = pairs.front().screened;
    if (strongest.success && options.early_exit_inliers > 0 &&
        strongest.homography.num_inliers >= options.early_exit_inliers) {
      strongest.candidates_tried = 0;  // counted above
      *candidates_tried += best.candidates_tried;
      return with_screened(std::move(strongest));
    }
    pairs.resize(std::min(pairs.size(), static_cast<std::size_t>(options.screen_keep)));
    Attempt group = MatchScreened(setup, meta, pairs, turns, &patches);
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

}  // namespace glvl
