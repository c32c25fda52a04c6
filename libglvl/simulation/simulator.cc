#include "libglvl/simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "libglvl/simulation/flight_path.h"
#include "libglvl/simulation/frame_renderer.h"
#include "libglvl/simulation/image_effects.h"
#include "libglvl/simulation/map_degradation.h"
#include "libglvl/simulation/scene_change.h"
#include "libglvl/simulation/seeding.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;
using simulation_internal::Stream;
using simulation_internal::StreamRng;

constexpr double kDegree = 3.14159265358979323846 / 180.0;
// Frames whose rays reach this far from nadir see too close to the horizon for a flat-ground
// view (and for a localizer).
constexpr double kMaxViewAngleDeg = 80;

double Wrap360(double degrees) {
  const double wrapped = std::fmod(degrees, 360.0);
  return wrapped < 0 ? wrapped + 360 : wrapped;
}

// Reflects `value` into [low, high].
double Reflect(double value, double low, double high) {
  if (high <= low) return low;
  for (int i = 0; i < 4 && (value < low || value > high); ++i) {
    value = value < low ? 2 * low - value : 2 * high - value;
  }
  return std::clamp(value, low, high);
}

// The largest box (east, north, width, height metres in `enu`) inside the map's outline, for
// maps that are north-up or nearly so; for others, a square inside the inscribed circle.
cv::Rect2d MapBox(const GeoMap& map, const LocalEnu& enu) {
  const double x0 = -0.5, y0 = -0.5, x1 = map.width() - 0.5, y1 = map.height() - 0.5;
  double west = -1e300, east = 1e300, south = -1e300, north = 1e300;
  std::vector<cv::Point2d> outline;
  constexpr int kSteps = 32;
  for (int i = 0; i <= kSteps; ++i) {
    const double t = static_cast<double>(i) / kSteps;
    const cv::Point2d top = enu.Forward(map.PixelToWgs84({x0 + t * (x1 - x0), y0}));
    const cv::Point2d bottom = enu.Forward(map.PixelToWgs84({x0 + t * (x1 - x0), y1}));
    const cv::Point2d left = enu.Forward(map.PixelToWgs84({x0, y0 + t * (y1 - y0)}));
    const cv::Point2d right = enu.Forward(map.PixelToWgs84({x1, y0 + t * (y1 - y0)}));
    north = std::min(north, top.y);
    south = std::max(south, bottom.y);
    west = std::max(west, left.x);
    east = std::min(east, right.x);
    outline.insert(outline.end(), {top, bottom, left, right});
  }
  if (west < east && south < north) return {west, south, east - west, north - south};
  // Not north-up: a square inside the largest circle about the map centre.
  const cv::Point2d centre = enu.Forward(map.PixelToWgs84({(x0 + x1) / 2, (y0 + y1) / 2}));
  double radius = 1e300;
  for (const cv::Point2d& p : outline) radius = std::min(radius, cv::norm(p - centre));
  const double half = radius / std::sqrt(2.0);
  return {centre.x - half, centre.y - half, 2 * half, 2 * half};
}

// printf-formats `value`; a value that rounds to zero is written without a minus sign.
std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  if (buffer[0] == '-' && std::strspn(buffer + 1, "0.") == std::strlen(buffer + 1)) {
    return buffer + 1;
  }
  return buffer;
}

}  // namespace

std::string SimulationReport::BriefReport() const {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer),
                "%d frames, %d poses tried (%d off the map, %d over holes), %d path positions "
                "skipped%s, %.1f s",
                frames, poses_tried, poses_off_map, poses_on_holes, positions_skipped,
                path_ended ? ", waypoints path ended" : "", seconds);
  return buffer;
}

std::string FrameName(int index, int frames) {
  int digits = 4;
  for (int n = 10000; n < frames && digits < 9; n *= 10) ++digits;
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "frame_%0*d.jpg", digits, index);
  return buffer;
}

struct FlightSimulator::Impl {
  Impl(const GeoMap& map_in, const SimulationOptions& options_in)
      : map(map_in),
        options(options_in),
        camera(options_in.camera.ToCamera()),
        renderer(map_in, camera),
        area(Centre(map_in, options_in.flight)),
        change(map_in, area, options_in.change, options_in.seed),
        rng(StreamRng(options_in.seed, Stream::kFlight)) {}

  static LatLon Centre(const GeoMap& map, const FlightOptions& flight) {
    GeoBounds bounds = map.extent();
    if (flight.area.size() == 4) {
      bounds.min_lat = std::max(bounds.min_lat, flight.area[0]);
      bounds.min_lon = std::max(bounds.min_lon, flight.area[1]);
      bounds.max_lat = std::min(bounds.max_lat, flight.area[2]);
      bounds.max_lon = std::min(bounds.max_lon, flight.area[3]);
      GLVL_CHECK_ARG(bounds.min_lat < bounds.max_lat && bounds.min_lon < bounds.max_lon,
                     "FlightOptions.area [" << flight.area[0] << ", " << flight.area[1] << ", "
                                            << flight.area[2] << ", " << flight.area[3]
                                            << "] does not overlap the map '" << map.path() << "'");
    }
    return {(bounds.min_lat + bounds.max_lat) / 2, (bounds.min_lon + bounds.max_lon) / 2};
  }

  void Plan();
  CameraPose SamplePose(const PathPoint& point, int attempt);

  GeoMap map;
  SimulationOptions options;
  Camera camera;
  FrameRenderer renderer;
  LocalEnu area;
  SceneChange change;
  cv::RNG rng;
  cv::Rect2d box;
  std::unique_ptr<FlightPath> path;
  double altitude = 0;  // nominal height of the next frame
  SimulationReport report;
  LatLon centre;
};

void FlightSimulator::Impl::Plan() {
  const FlightOptions& flight = options.flight;
  centre = area.origin();
  const double view_deg = renderer.max_ray_angle_deg() + flight.max_tilt_deg;
  GLVL_CHECK_ARG(view_deg < kMaxViewAngleDeg,
                 "the frame corners are " << renderer.max_ray_angle_deg()
                                          << " deg from the optical axis and FlightOptions."
                                             "max_tilt_deg = "
                                          << flight.max_tilt_deg << ": rays reach " << view_deg
                                          << " deg from nadir, must be < " << kMaxViewAngleDeg
                                          << " (narrow the field of view or reduce the tilt)");
  cv::Rect2d region = MapBox(map, area);
  if (flight.area.size() == 4) {
    const cv::Point2d sw = area.Forward({flight.area[0], flight.area[1]});
    const cv::Point2d ne = area.Forward({flight.area[2], flight.area[3]});
    const cv::Point2d nw = area.Forward({flight.area[2], flight.area[1]});
    const cv::Point2d se = area.Forward({flight.area[0], flight.area[3]});
    const double west = std::max(sw.x, nw.x), east = std::min(se.x, ne.x);
    const double south = std::max(sw.y, se.y), north = std::min(nw.y, ne.y);
    region &= cv::Rect2d(west, south, east - west, north - south);
  }

  std::vector<Waypoint> waypoints;
  double highest = flight.altitude_max_m;
  if (flight.path == PathKind::kWaypoints) {
    waypoints = ReadWaypoints(flight.waypoints);
    const bool all_have_altitude = std::all_of(waypoints.begin(), waypoints.end(),
                                               [](const Waypoint& w) { return w.altitude_m; });
    if (all_have_altitude) {
      highest = 0;
      for (const Waypoint& w : waypoints) highest = std::max(highest, *w.altitude_m);
    }
  }
  // The farthest ground point any frame pixel sees, from the point below the camera.
  const double reach = highest * std::tan(view_deg * kDegree);
  box = cv::Rect2d(region.x + reach, region.y + reach, region.width - 2 * reach,
                   region.height - 2 * reach);
  if (box.width < 0 || box.height < 0) {
    const double fits =
        std::max(0.0, std::min(region.width, region.height)) / 2 / std::tan(view_deg * kDegree);
    GLVL_THROW_ARG("FlightOptions.altitude_max_m = "
                   << highest << " m is too high for the map '" << map.path() << "'"
                   << (flight.area.empty() ? "" : " within FlightOptions.area") << " ("
                   << std::lround(std::max(0.0, region.width)) << " m x "
                   << std::lround(std::max(0.0, region.height))
                   << " m): a frame seen from there reaches " << std::lround(reach)
                   << " m from the point below the camera, so no position keeps it on the map; "
                   << "fly at most " << std::floor(fits * 10) / 10
                   << " m high, or narrow the field of view, reduce max_tilt_deg or use a "
                   << "larger map");
  }

  const double spacing = flight.FrameSpacing();
  if (flight.path == PathKind::kLawnmower) {
    double line_spacing = flight.line_spacing_m;
    if (line_spacing == 0) {
      const double mean_altitude = (flight.altitude_min_m + flight.altitude_max_m) / 2;
      line_spacing = mean_altitude * camera.width / camera.fx * (1 - flight.side_overlap);
    }
    path = MakeLawnmowerPath(box, spacing, line_spacing);
  } else if (flight.path == PathKind::kRandomWalk) {
    path = MakeRandomWalkPath(box, spacing, flight.turn_sigma_deg);
  } else {
    std::vector<cv::Point2d> points;
    std::vector<std::optional<double>> altitudes;
    for (const Waypoint& w : waypoints) {
      points.push_back(area.Forward(w.position));
      altitudes.push_back(w.altitude_m);
    }
    path = MakePolylinePath(points, altitudes, spacing);
  }
  altitude = rng.uniform(flight.altitude_min_m, flight.altitude_max_m + 1e-9);
}

CameraPose FlightSimulator::Impl::SamplePose(const PathPoint& point, int attempt) {
  const FlightOptions& flight = options.flight;
  CameraPose pose;
  pose.position = area.Reverse(point.east_north);
  if (point.altitude_m) {
    pose.height_m = *point.altitude_m;
  } else if (attempt == 0) {
    pose.height_m = altitude;
  } else {
    // Lower is likelier to fit between holes and edges.
    pose.height_m = rng.uniform(flight.altitude_min_m, altitude + 1e-9);
  }
  // The track as a true azimuth at the camera (the area frame's north differs by the meridian
  // convergence).
  const cv::Point2d ahead = point.east_north + cv::Point2d(std::sin(point.track_deg * kDegree),
                                                           std::cos(point.track_deg * kDegree));
  const double track = GeodesicAzimuth(pose.position, area.Reverse(ahead));
  const double jitter = rng.gaussian(1.0) * flight.heading_jitter_deg;
  if (flight.heading == HeadingMode::kTrack) {
    pose.yaw_deg = Wrap360(track + jitter);
  } else if (flight.heading == HeadingMode::kFixed) {
    pose.yaw_deg = Wrap360(flight.heading_deg + jitter);
  } else {
    pose.yaw_deg = rng.uniform(0.0, 360.0);
  }
  // Tilt uniform in a disc of radius max_tilt_deg: forward (pitch) and sideways (roll) parts.
  const double tilt = flight.max_tilt_deg * std::sqrt(rng.uniform(0.0, 1.0));
  const double direction = rng.uniform(0.0, 2 * CV_PI);
  pose.pitch_deg = -90 + tilt * std::cos(direction);
  pose.roll_deg = tilt * std::sin(direction);
  return pose;
}

FlightSimulator::FlightSimulator(const GeoMap& map, const SimulationOptions& options) {
  ThrowIfInvalid(options);
  impl_ = std::make_unique<Impl>(map, options);
  impl_->Plan();
}

FlightSimulator::~FlightSimulator() = default;

const Camera& FlightSimulator::camera() const { return impl_->camera; }
const SimulationOptions& FlightSimulator::options() const { return impl_->options; }
const SimulationReport& FlightSimulator::report() const { return impl_->report; }
const LatLon& FlightSimulator::area_centre() const { return impl_->centre; }
const cv::Rect2d& FlightSimulator::area_box() const { return impl_->box; }

bool FlightSimulator::Next(SimulatedFrame* frame) {
  Impl& m = *impl_;
  const FlightOptions& flight = m.options.flight;
  if (m.report.frames >= flight.frames) return false;
  SceneChange* change = m.change.has_regions() ? &m.change : nullptr;
  int skipped = 0;
  while (true) {
    PathPoint point;
    if (!m.path->Next(m.rng, &point)) {
      m.report.path_ended = true;
      return false;
    }
    for (int attempt = 0; attempt < flight.max_pose_tries; ++attempt) {
      const PathPoint candidate = attempt == 0 ? point : m.path->Retry(attempt, m.rng);
      const CameraPose pose = m.SamplePose(candidate, attempt);
      cv::Mat image;
      ++m.report.poses_tried;
      const RenderStatus status = m.renderer.Render(pose, change, &image);
      if (status == RenderStatus::kOffMap) {
        ++m.report.poses_off_map;
        continue;
      }
      if (status == RenderStatus::kHole) {
        ++m.report.poses_on_holes;
        continue;
      }
      m.path->Accept(candidate);
      m.altitude = Reflect(pose.height_m + m.rng.uniform(-1.0, 1.0) * flight.altitude_step_m,
                           flight.altitude_min_m, flight.altitude_max_m);

      SimulatedFrame& out = *frame;
      out.index = m.report.frames;
      out.name = FrameName(out.index, flight.frames);
      out.pose = pose;
      out.centre = FrameCentre(m.camera, pose);
      out.camera_altitude_m = flight.ground_altitude_m + pose.height_m;
      m.change.ApplySeason(&image);
      cv::RNG imaging_rng = StreamRng(m.options.seed, Stream::kImaging, out.index);
      cv::Mat recorded = ApplyImaging(image, m.options.imaging, imaging_rng);
      out.blackout = flight.blackout_start >= 0 && out.index >= flight.blackout_start &&
                     out.index < flight.blackout_start + flight.blackout_frames;
      if (out.blackout) recorded.setTo(cv::Scalar::all(0));
      out.dropped = flight.drop_probability > 0 &&
                    StreamRng(m.options.seed, Stream::kDrop, out.index).uniform(0.0, 1.0) <
                        flight.drop_probability;
      out.jpeg = EncodeJpeg(recorded, m.options.imaging.jpeg_quality);
      out.image = cv::imdecode(out.jpeg, cv::IMREAD_COLOR);
      cv::RNG meta_rng = StreamRng(m.options.seed, Stream::kMeta, out.index);
      const MetaOptions& meta = m.options.meta;
      out.meta = FrameMeta();
      out.meta.rel_alt_m = pose.height_m + meta_rng.gaussian(1.0) * meta.altitude_noise_m;
      const double heading_error = meta_rng.gaussian(1.0) * meta.heading_noise_deg;
      if (meta.heading) out.meta.yaw_deg = Wrap360(pose.yaw_deg + heading_error);
      if (meta.attitude) {
        out.meta.pitch_deg = pose.pitch_deg;
        out.meta.roll_deg = pose.roll_deg;
      }
      ++m.report.frames;
      return true;
    }
    ++m.report.positions_skipped;
    if (++skipped > flight.max_skipped_positions) {
      GLVL_THROW_IO("no valid pose for frame "
                    << m.report.frames << " at " << skipped << " consecutive path positions ("
                    << flight.max_pose_tries << " poses each): every footprint left the map '"
                    << m.map.path() << "' or touched a hole (" << m.report.poses_off_map
                    << " off the map, " << m.report.poses_on_holes << " over holes so far); "
                    << "lower FlightOptions.altitude_max_m (" << flight.altitude_max_m
                    << " m) or max_tilt_deg (" << flight.max_tilt_deg
                    << " deg), or choose an area or path over the map's data");
    }
  }
}

SimulationReport Simulate(const GeoMap& map, const SimulationOptions& options,
                          const std::string& output_dir, const ProgressCallback& progress) {
  const Timer timer;
  FlightSimulator simulator(map, options);  // validates before anything is written
  const fs::path root(output_dir);
  const fs::path frames_dir = root / "frames";
  std::error_code error;
  fs::create_directories(frames_dir, error);
  GLVL_CHECK_IO(!error && fs::is_directory(frames_dir),
                "cannot create output folder '" << frames_dir.string() << "'"
                                                << (error ? ": " + error.message() : ""));
  // Frames of an earlier run into the same folder would mix with this one.
  const std::regex frame_pattern(R"(frame_[0-9]+\.jpg)");
  for (const fs::directory_entry& entry : fs::directory_iterator(frames_dir)) {
    if (entry.is_regular_file() &&
        std::regex_match(entry.path().filename().string(), frame_pattern)) {
      fs::remove(entry.path());
    }
  }

  const auto open = [&](const std::string& name) {
    std::ofstream file(root / name, std::ios::binary);
    GLVL_CHECK_IO(file.good(), "cannot write '" << (root / name).string() << "'");
    return file;
  };
  std::ofstream truth = open("truth.csv");
  std::ofstream meta = open("meta.csv");
  truth << "frame,lat,lon,rel_alt_m,yaw_deg,pitch_deg,roll_deg,cam_lat,cam_lon,cam_alt_m\n";
  meta << "frame,rel_alt_m" << (options.meta.heading ? ",yaw_deg" : "")
       << (options.meta.attitude ? ",pitch_deg,roll_deg" : "") << "\n";

  SimulatedFrame frame;
  const std::size_t total = static_cast<std::size_t>(options.flight.frames);
  while (simulator.Next(&frame)) {
    if (frame.dropped) {
      if (progress) progress(static_cast<std::size_t>(frame.index + 1), total);
      continue;
    }
    const fs::path image_path = frames_dir / frame.name;
    std::ofstream image(image_path, std::ios::binary);
    image.write(reinterpret_cast<const char*>(frame.jpeg.data()),
                static_cast<std::streamsize>(frame.jpeg.size()));
    GLVL_CHECK_IO(image.good(), "cannot write '" << image_path.string() << "'");
    const CameraPose& pose = frame.pose;
    truth << frame.name << "," << Format("%.10f", frame.centre.lat) << ","
          << Format("%.10f", frame.centre.lon) << "," << Format("%.4f", pose.height_m) << ","
          << Format("%.6f", pose.yaw_deg) << "," << Format("%.6f", pose.pitch_deg) << ","
          << Format("%.6f", pose.roll_deg) << "," << Format("%.10f", pose.position.lat) << ","
          << Format("%.10f", pose.position.lon) << "," << Format("%.4f", frame.camera_altitude_m)
          << "\n";
    meta << frame.name << "," << Format("%.2f", *frame.meta.rel_alt_m);
    if (frame.meta.yaw_deg) meta << "," << Format("%.2f", *frame.meta.yaw_deg);
    if (frame.meta.pitch_deg) {
      meta << "," << Format("%.2f", *frame.meta.pitch_deg) << ","
           << Format("%.2f", *frame.meta.roll_deg);
    }
    meta << "\n";
    if (progress) progress(static_cast<std::size_t>(frame.index + 1), total);
  }
  truth.close();
  meta.close();
  GLVL_CHECK_IO(truth && meta, "error writing truth.csv or meta.csv in '" << output_dir << "'");

  Config camera_config;
  simulator.camera().WriteTo(&camera_config);
  camera_config.Save((root / "camera.yaml").string());
  options.ToConfig().Save((root / "config.yaml").string());
  if (options.map_degradation.IsActive()) {
    WriteDegradedMap(map, options.map_degradation, (root / "map.tif").string());
  }
  SimulationReport report = simulator.report();
  report.seconds = timer.Seconds();
  return report;
}

}  // namespace glvl
