#include "libglvl/tracking/tracker.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "libglvl/localization/integrity.h"
#include "libglvl/tracking/track_filter.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {

bool TrackingOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(map_interval >= 1, "TrackingOptions.map_interval", map_interval, ">= 1");
  GLVL_REQUIRE(search_sigma_m > 0, "TrackingOptions.search_sigma_m", search_sigma_m, "> 0");
  GLVL_REQUIRE(gate_risk > 0 && gate_risk < 0.5, "TrackingOptions.gate_risk", gate_risk,
               "in (0, 0.5)");
  GLVL_REQUIRE(max_gated >= 1, "TrackingOptions.max_gated", max_gated, ">= 1");
  GLVL_REQUIRE(odometry_noise >= 0, "TrackingOptions.odometry_noise", odometry_noise, ">= 0");
  GLVL_REQUIRE(dead_reckoning_noise >= 0, "TrackingOptions.dead_reckoning_noise",
               dead_reckoning_noise, ">= 0");
  GLVL_REQUIRE(coast_noise >= 0, "TrackingOptions.coast_noise", coast_noise, ">= 0");
  GLVL_REQUIRE(odometry_floor_m > 0, "TrackingOptions.odometry_floor_m", odometry_floor_m, "> 0");
  GLVL_REQUIRE(coast_floor_m > 0, "TrackingOptions.coast_floor_m", coast_floor_m, "> 0");
  GLVL_REQUIRE(lost_sigma_m > search_sigma_m, "TrackingOptions.lost_sigma_m", lost_sigma_m,
               "> search_sigma_m (" << search_sigma_m << ")");
  GLVL_REQUIRE(compass_sigma_deg >= 0, "TrackingOptions.compass_sigma_deg", compass_sigma_deg,
               ">= 0 (0: the compass is not used)");
  GLVL_REQUIRE(compass_gate_deg > 0, "TrackingOptions.compass_gate_deg", compass_gate_deg, "> 0");
  GLVL_REQUIRE(map_heading_sigma_deg > 0, "TrackingOptions.map_heading_sigma_deg",
               map_heading_sigma_deg, "> 0");
  GLVL_REQUIRE(min_search_radius_m > 0, "TrackingOptions.min_search_radius_m",
               min_search_radius_m, "> 0");
  GLVL_REQUIRE(local_min_inliers >= 0, "TrackingOptions.local_min_inliers", local_min_inliers,
               ">= 0 (0: none)");
  return odometry.IsValid(error);
}

void Bind(Config& block, TrackingOptions* o) {
  block.Read("enabled", &o->enabled);
  block.Read("map_interval", &o->map_interval);
  block.Read("search_sigma_m", &o->search_sigma_m);
  block.Read("gate_risk", &o->gate_risk);
  block.Read("max_gated", &o->max_gated);
  block.Read("odometry_noise", &o->odometry_noise);
  block.Read("odometry_floor_m", &o->odometry_floor_m);
  block.Read("coast_noise", &o->coast_noise);
  block.Read("coast_floor_m", &o->coast_floor_m);
  block.Read("lost_sigma_m", &o->lost_sigma_m);
  block.Read("min_search_radius_m", &o->min_search_radius_m);
  block.Read("local_search", &o->local_search);
  block.Read("local_min_inliers", &o->local_min_inliers);
  block.Read("start_from_prior", &o->start_from_prior);
  block.Read("dead_reckoning_noise", &o->dead_reckoning_noise);
  block.Read("compass_sigma_deg", &o->compass_sigma_deg);
  block.Read("compass_gate_deg", &o->compass_gate_deg);
  block.Read("map_heading_sigma_deg", &o->map_heading_sigma_deg);
  BindBlock(block, "odometry", &o->odometry);
}

TrackingOptions TrackingOptions::FromConfig(Config& config) {
  Config block = config.Block("tracking");
  return ReadOptions<TrackingOptions>(block);
}

namespace {

// The frame the odometry matches the next one against, as the track was after it.
struct Anchor {
  bool valid = false;
  int index = 0;                // frame number in the flight
  TrackFilter filter;           // the track after that frame
  cv::Matx33d map_from_frame;   // its frame -> map homography (measured or chained)
  double distance_m = 0;        // flown from the last map fix the chain rests on to that frame
  std::optional<double> altitude_m;  // its height above the ground (FrameMeta::rel_alt_m)
  double heading_var = 0;            // of its chain's heading, degrees^2
};

cv::Matx33d Translation(const cv::Point2d& shift) {
  return cv::Matx33d(1, 0, shift.x, 0, 1, shift.y, 0, 0, 1);
}

// Scales by `scale` and turns by `turn_rad` (clockwise on the y-down image) about map pixel `at`.
cv::Matx33d AboutPoint(const cv::Point2d& at, double scale, double turn_rad) {
  const double c = scale * std::cos(turn_rad), s = scale * std::sin(turn_rad);
  return Translation(at) * cv::Matx33d(c, -s, 0, s, c, 0, 0, 0, 1) * Translation(-at);
}

}  // namespace

struct Tracker::Impl {
  const Localizer& localizer;
  TrackingOptions options;
  FrameOdometry odometry;
  double gate2;        // squared Mahalanobis gate
  double map_reach_m;  // the map's diagonal: a search radius past it searches the whole map
  double map_accuracy_m;  // the map's georeference accuracy (integrity.map_accuracy_m)

  int index = -1;  // frames seen
  TrackFilter filter;
  cv::Matx33d map_from_frame = cv::Matx33d::eye();  // the last frame's, measured or chained
  Anchor anchor;
  double distance_m = 0;       // flown since the map fix the chain rests on
  bool chain_from_prior = false;  // the chain rests on a position prior, altitude and compass
  double heading_var = 0;  // variance of the chain's heading, degrees^2
  // A frame-to-frame turn's own error, degrees^2 per step.
  static constexpr double kStepHeadingVariance = 0.2 * 0.2;
  cv::Point2d velocity{0, 0};  // metres per frame, east and north
  std::optional<double> velocity_yaw_deg;  // the compass when it was measured
  int coast_frames = 0;        // frames in a row without measured motion
  int frames_since_search = 0;
  int failed_searches = 0;  // map searches in a row that found nothing, on frames with texture
  int frames_lost = 0;  // frames in a row without a track (lost or not yet started)
  int gated_in_row = 0;
  cv::Size last_size;  // of the last frame with pixels

  Impl(const Localizer& localizer, const TrackingOptions& options)
      : localizer(localizer), options(options), odometry(options.odometry) {
    gate2 = -2 * std::log(options.gate_risk);
    const GeoMap& map = localizer.map();
    map_reach_m = std::hypot(map.width(), map.height()) * map.meters_per_pixel();
    map_accuracy_m = localizer.options().integrity.MapAccuracy(map.meters_per_pixel());
  }

  // The map's accuracy (map.accuracy_m) is partly an offset shared by every fix on the map (its
  // georeference against the world) and partly each fix's own (the change between the dates):
  // the benchmark's cross-date flights show both, so half its variance is taken as shared. That
  // half stays out of the fixes' sigmas in the filter (fusing fixes does not average it away)
  // and goes back into the sigma reported (Sigma()).
  static constexpr double kSharedMapVariance = 0.5;
  double FitSigma(double fix_sigma_m) const {
    return std::sqrt(std::max(fix_sigma_m * fix_sigma_m - kSharedMapVariance * map_accuracy_m *
                                                              map_accuracy_m,
                              kMinFitSigmaM * kMinFitSigmaM));
  }
  double Sigma() const {
    return std::sqrt(std::pow(filter.sigma_m(), 2) +
                     kSharedMapVariance * map_accuracy_m * map_accuracy_m);
  }
  bool Tracked() const { return filter.initialized() && Sigma() <= options.lost_sigma_m; }
  static constexpr double kMinFitSigmaM = 0.05;

  // Steps 1: the motion since the anchor, or a coast. Returns the source of the prediction.
  FixSource Predict(const FrameMotion& motion, const cv::Point2d& centre, const FrameMeta& meta);
  // Starts the track at the frame's position prior when it is tight enough to track (sigma =
  // radius / 3 <= lost_sigma_m) and the frame says how it sees the ground (altitude, camera or
  // EXIF focal length, heading); the chain is the nadir view that implies. False otherwise.
  bool StartFromPrior(const FrameInput& frame, const cv::Size& size, const cv::Point2d& centre);
  // The frame's search prior: around the track, widening while lost; the frame's own otherwise.
  void SetSearchPrior(FrameMeta* meta) const;
  // Whether this frame searches the map: at the interval the track's state asks for, or at once
  // when the track has only a prediction or a prior (`source`).
  bool SearchDue(const cv::Mat& image, FixSource source) const;
  // The map search of this frame and its fix weighed against the track (result->map_*).
  void Search(const cv::Mat& image, const FrameInput& frame, const cv::Point2d& centre,
              FrameResult* result);
  // This frame as the odometry's next reference, as the track now stands.
  void KeepAnchor(const FrameMeta& meta);
  // result->fix: the track's estimate, or why there is none.
  void Report(const cv::Point2d& centre, FrameResult* result) const;
  // Steps 3: what the track makes of a map fix; updates the filter and the chain.
  std::string UseMapFix(const Fix& map_fix, const cv::Point2d& centre, FixSource* source);
  // The map fix's homography as the chain's next link: its ground scale replaced by the one the
  // altitude implies when the two disagree by more than kScaleAgreement (a fit to a map of
  // another date can be 30% off in scale, which every later step would carry).
  cv::Matx33d ChainFrom(const Fix& map_fix, const cv::Point2d& centre) const;
  static constexpr double kScaleAgreement = 0.1;
};

FixSource Tracker::Impl::Predict(const FrameMotion& motion, const cv::Point2d& centre,
                                  const FrameMeta& meta) {
  const GeoMap& map = localizer.map();
  const std::optional<double>& altitude_m = meta.rel_alt_m;
  if (motion.success && anchor.valid) {
    cv::Matx33d chained = anchor.map_from_frame * motion.previous_from_current;
    // Each step's small scale error would compound along the chain; with the altitude of both
    // frames (a barometer), the chain's ground scale follows their ratio instead.
    if (altitude_m && anchor.altitude_m && *altitude_m > 0 && *anchor.altitude_m > 0) {
      const double expected =
          HomographyScale(anchor.map_from_frame, centre) * *altitude_m / *anchor.altitude_m;
      chained = AboutPoint(ApplyHomography(chained, centre),
                           expected / HomographyScale(chained, centre), 0) *
                chained;
    }
    // Its heading likewise rests on one map fix (off by several degrees on a map of another
    // date); the compass, noisy frame by frame but unbiased, pulls it back (a Kalman filter of the
    // chain's heading error). A compass reading more than compass_gate_deg off is ignored (a DJI
    // gimbal yaw can read the reverse).
    heading_var = anchor.heading_var + kStepHeadingVariance;
    if (meta.yaw_deg && options.compass_sigma_deg > 0) {
      const double off =
          std::remainder(MapFramePose(map, chained, centre).heading_deg - *meta.yaw_deg, 360.0);
      if (std::abs(off) <= options.compass_gate_deg) {
        const double gain =
            heading_var / (heading_var + options.compass_sigma_deg * options.compass_sigma_deg);
        // Turned back by the gain's share of the difference.
        chained = AboutPoint(ApplyHomography(chained, centre), 1, -gain * off * CV_PI / 180) *
                  chained;
        heading_var *= 1 - gain;
      }
    }
    const LatLon from = MapFramePose(map, anchor.map_from_frame, centre).position;
    const LatLon to = MapFramePose(map, chained, centre).position;
    const cv::Point2d step = anchor.filter.ToPlane(to) - anchor.filter.ToPlane(from);
    const int frames = std::max(1, index - anchor.index);
    filter = anchor.filter;
    // The chain's scale and turn errors are those of the homography it rests on, the same for
    // every step since: its drift grows linearly with the distance flown since that map fix
    // (variance (k D)^2 after D metres), plus each step's own pixel noise.
    const double before = anchor.distance_m;
    distance_m = before + std::hypot(step.x, step.y);
    const double noise = chain_from_prior ? options.dead_reckoning_noise : options.odometry_noise;
    const double drift2 = std::pow(noise * distance_m, 2) - std::pow(noise * before, 2);
    filter.Move(step, std::sqrt(drift2 + frames * std::pow(options.odometry_floor_m, 2)));
    map_from_frame = chained;
    velocity = step / frames;
    velocity_yaw_deg = meta.yaw_deg;
    coast_frames = 0;
    return FixSource::kOdometry;
  }
  // No motion: the last velocity, its error growing linearly (variance k^2 after k frames).
  ++coast_frames;
  const double velocity_sigma =
      options.coast_noise * std::hypot(velocity.x, velocity.y) + options.coast_floor_m;
  // A drone flies where it points: with the compass then and now, the velocity turns with it.
  cv::Point2d guess = velocity;
  if (velocity_yaw_deg && meta.yaw_deg) {
    const double turn = (*meta.yaw_deg - *velocity_yaw_deg) * CV_PI / 180;  // clockwise
    guess = {velocity.x * std::cos(turn) + velocity.y * std::sin(turn),
             -velocity.x * std::sin(turn) + velocity.y * std::cos(turn)};
  }
  filter.Move(guess, velocity_sigma * std::sqrt(2.0 * coast_frames - 1));
  // The chain follows: the last homography shifted to the predicted centre.
  const LatLon predicted = filter.position();
  const cv::Point2d shift =
      map.Wgs84ToPixel(predicted) - ApplyHomography(map_from_frame, centre);
  map_from_frame = Translation(shift) * map_from_frame;
  return FixSource::kPredicted;
}

bool Tracker::Impl::StartFromPrior(const FrameInput& frame, const cv::Size& size,
                                   const cv::Point2d& centre) {
  const FrameMeta& meta = frame.meta;
  if (!meta.prior_lat || !meta.HasValidPrior() || !meta.rel_alt_m || !meta.yaw_deg ||
      !(*meta.rel_alt_m > 0)) {
    return false;
  }
  const double sigma = *meta.prior_radius_m / 3;
  if (sigma > options.lost_sigma_m) return false;
  std::optional<Camera> camera;
  try {
    camera = FrameCamera(frame, size);
  } catch (const std::invalid_argument&) {
    return false;  // a camera of another aspect ratio: Localize says so
  }
  if (!camera) return false;
  const LatLon position{*meta.prior_lat, *meta.prior_lon};
  filter.Reset(position, sigma);
  map_from_frame = NadirMapFromFrame(localizer.map(), {position, *meta.yaw_deg},
                                     *meta.rel_alt_m / ((camera->fx + camera->fy) / 2), centre);
  distance_m = 0;
  chain_from_prior = true;
  heading_var = std::pow(options.compass_sigma_deg, 2);  // the chain's heading is the compass's
  coast_frames = 0;
  return true;
}

void Tracker::Impl::SetSearchPrior(FrameMeta* meta) const {
  if (!filter.initialized()) return;  // no track yet: the frame's own prior, if any
  const double gate_radius = std::sqrt(gate2) * AxisSigma(filter.sigma_m());
  double radius = std::max(options.min_search_radius_m, 2 * gate_radius);
  if (!Tracked()) {
    radius = std::max(radius, options.min_search_radius_m * std::pow(2.0, frames_lost));
  }
  if (radius >= map_reach_m) {  // the whole map: only the frame's own prior limits it
    return;
  }
  const LatLon centre = filter.position();
  meta->prior_lat = centre.lat;
  meta->prior_lon = centre.lon;
  meta->prior_radius_m = radius;
}

cv::Matx33d Tracker::Impl::ChainFrom(const Fix& map_fix, const cv::Point2d& centre) const {
  const double ratio = map_fix.evidence.scale_ratio;  // the fit's scale over the altitude's
  if (!(ratio > 0) || std::abs(ratio - 1) <= kScaleAgreement) return map_fix.map_from_frame;
  return AboutPoint(ApplyHomography(map_fix.map_from_frame, centre), 1 / ratio, 0) *
         map_fix.map_from_frame;
}

std::string Tracker::Impl::UseMapFix(const Fix& map_fix, const cv::Point2d& centre,
                                     FixSource* source) {
  const LatLon position{map_fix.lat, map_fix.lon};
  const double fit_sigma = FitSigma(map_fix.sigma_m);
  // The chain rests on this fix from now on.
  const auto rest_on_fix = [&] {
    map_from_frame = ChainFrom(map_fix, centre);
    distance_m = 0;
    chain_from_prior = false;
    heading_var = std::pow(options.map_heading_sigma_deg, 2);
    gated_in_row = 0;
    *source = FixSource::kMap;
  };
  const auto start = [&](const std::string& status) {
    filter.Reset(position, fit_sigma);
    coast_frames = 0;
    rest_on_fix();
    return status;
  };
  if (!Tracked()) return start(filter.initialized() ? "track resumed" : "track started");
  const double d2 = filter.Mahalanobis2(position, fit_sigma);
  if (d2 > gate2) {
    if (++gated_in_row >= options.max_gated) {
      return start(GLVL_MESSAGE("track reset: " << gated_in_row
                                                << " trusted map fixes in a row disagreed "
                                                   "with it"));
    }
    const double off = GeodesicDistance(filter.position(), position);
    return GLVL_MESSAGE("gated: " << std::lround(off) << " m from the track (sigma "
                                  << std::round(filter.sigma_m() * 10) / 10 << " m, fix sigma "
                                  << std::round(fit_sigma * 10) / 10
                                  << " m; Mahalanobis " << std::round(std::sqrt(d2) * 10) / 10
                                  << " > " << std::round(std::sqrt(gate2) * 10) / 10
                                  << ", tracking.gate_risk " << options.gate_risk << ")");
  }
  filter.Update(position, fit_sigma);
  rest_on_fix();
  return "used";
}

Tracker::Tracker(const Localizer& localizer, const TrackingOptions& options)
    : impl_(std::make_unique<Impl>(localizer, options)) {
  std::string error;
  GLVL_CHECK_ARG(options.IsValid(&error), error);
}

Tracker::~Tracker() = default;

bool Tracker::tracking() const { return impl_->Tracked(); }

void Tracker::Reset() {
  // A fresh state, every field at its initial value (a list of fields to reset by hand had
  // missed the chain's distance and heading variance).
  impl_ = std::make_unique<Impl>(impl_->localizer, impl_->options);
}

bool Tracker::Impl::SearchDue(const cv::Mat& image, FixSource source) const {
  // A search costs 10-30 times a motion step, and one that fails costs as much: past
  // search_sigma_m the interval halves rather than searching every frame.
  // Without a track, every frame is searched over the map (or the prior's widening circle),
  // but where the map does not match at all each failed search costs a second: after every 8
  // failures on frames with texture in a row, one frame more is skipped, up to map_interval.
  const int interval =
      !Tracked()                          ? 1 + std::min(failed_searches / 8,
                                                         options.map_interval - 1)
      : Sigma() > options.search_sigma_m ? (options.map_interval + 1) / 2
                                          : options.map_interval;
  return !image.empty() &&
         (frames_since_search >= interval ||
          (Tracked() && (source == FixSource::kPredicted || source == FixSource::kPrior)));
}

void Tracker::Impl::Search(const cv::Mat& image, const FrameInput& frame,
                           const cv::Point2d& centre, FrameResult* result) {
  FrameInput input = frame;
  SetSearchPrior(&input.meta);
  if (options.local_search && Tracked()) {  // near the track, at the chain's heading
    input.local_search = true;
    input.meta.yaw_deg = MapFramePose(localizer.map(), map_from_frame, centre).heading_deg;
  }
  result->map_fix = localizer.Localize(image, input);
  Fix& map_fix = result->map_fix;
  if (input.local_search && map_fix.success && map_fix.inliers < options.local_min_inliers) {
    map_fix.success = false;
    map_fix.rejected = true;
    map_fix.reason = GLVL_MESSAGE("not trusted: " << map_fix.inliers
                                  << " inliers in a local search, fewer than "
                                     "tracking.local_min_inliers "
                                  << options.local_min_inliers);
  }
  result->map_searched = true;
  frames_since_search = 0;
  // The map fix against the track. A frame without features (blank) says nothing of the map:
  // it resets the count.
  const bool textured = odometry.last_frame_kept();
  failed_searches = result->map_fix.success || !textured ? 0 : failed_searches + 1;
  if (result->map_fix.success) {
    result->map_status = UseMapFix(result->map_fix, centre, &result->source);
  } else {
    result->map_status = result->map_fix.rejected ? result->map_fix.reason
                                                  : "no fix: " + result->map_fix.reason;
  }
}

void Tracker::Impl::KeepAnchor(const FrameMeta& meta) {
  anchor.valid = true;
  anchor.index = index;
  anchor.filter = filter;
  anchor.map_from_frame = map_from_frame;
  anchor.distance_m = distance_m;
  anchor.altitude_m = meta.rel_alt_m;
  anchor.heading_var = heading_var;
}

void Tracker::Impl::Report(const cv::Point2d& centre, FrameResult* result) const {
  Fix& fix = result->fix;
  if (result->source == FixSource::kMap) fix = result->map_fix;  // its evidence and homography
  if (Tracked()) {
    const LatLon position = filter.position();
    fix.success = true;
    fix.rejected = false;
    fix.reason.clear();
    fix.lat = position.lat;
    fix.lon = position.lon;
    fix.heading_deg = MapFramePose(localizer.map(), map_from_frame, centre).heading_deg;
    fix.sigma_m = Sigma();
    fix.pl_m = ProtectionLevel(fix.sigma_m, localizer.options().integrity.risk);
    fix.map_from_frame = map_from_frame;
    return;
  }
  result->source = FixSource::kNone;
  fix = Fix();
  if (filter.initialized()) {
    fix.reason = GLVL_MESSAGE("lost: the track's sigma " << std::lround(Sigma())
                              << " m exceeds tracking.lost_sigma_m " << options.lost_sigma_m
                              << " after " << coast_frames << " frames without motion; map: "
                              << (result->map_fix.reason.empty() ? "no search"
                                                                 : result->map_fix.reason));
  } else {
    fix.reason = result->map_fix.reason;  // no track yet: why the map search found nothing
  }
}


FrameResult Tracker::Track(const cv::Mat& image, const FrameInput& frame) {
  Impl& impl = *impl_;
  const TrackingOptions& options = impl.options;
  Timer timer;
  ++impl.index;
  FrameResult result;
  result.frame = frame.name;
  // An unreadable frame (no pixels) moves the track by a guess and is not searched.
  const cv::Size size = image.empty() ? impl.last_size : image.size();
  impl.last_size = size;
  cv::Point2d centre((size.width - 1) / 2.0, (size.height - 1) / 2.0);
  try {
    centre = PrincipalPoint(frame.camera, size);
  } catch (const std::invalid_argument&) {
    // A camera of another aspect ratio: Localize reports it; the image centre serves the track.
  }

  // 1. The motion from the previous frame, and the prediction.
  FrameMotion motion;
  if (!image.empty()) motion = impl.odometry.Next(image, frame.camera);
  result.source = FixSource::kNone;
  if (impl.filter.initialized()) {
    result.source = impl.Predict(motion, centre, frame.meta);
  } else if (options.start_from_prior && !image.empty() &&
             impl.StartFromPrior(frame, image.size(), centre)) {
    result.source = FixSource::kPrior;
  }
  ++impl.frames_since_search;

  // 2. The map search, when the track needs one, and its fix against the track.
  if (impl.SearchDue(image, result.source)) {
    impl.Search(image, frame, centre, &result);
  } else {
    result.map_status = "not searched";
  }
  impl.frames_lost = impl.Tracked() ? 0 : impl.frames_lost + 1;
  // The odometry's next reference: this frame, when it had features.
  if (!image.empty() && impl.odometry.last_frame_kept() && impl.filter.initialized()) {
    impl.KeepAnchor(frame.meta);
  }
  // 3. The report: the track's estimate.
  impl.Report(centre, &result);
  result.fix.time_s = timer.Seconds();
  return result;
}

}  // namespace glvl
