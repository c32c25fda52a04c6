// The flight simulator: renders a flight over any GeoMap with exact ground truth.
//
//   GeoMap map = GeoMap::Open("ortho.tif");
//   SimulationOptions options;                    // or SimulationOptions::FromConfig(config)
//   options.flight.frames = 100;
//   SimulationReport report = Simulate(map, options, "out/");
//
// writes, in out/:
//   frames/frame_0000.jpg ...  the frames (JPEG), as the camera records them (a dropped frame,
//                FlightOptions::drop_probability, leaves a gap in the numbers);
//   truth.csv    frame,lat,lon,rel_alt_m,yaw_deg,pitch_deg,roll_deg,cam_lat,cam_lon,cam_alt_m:
//                lat, lon = the ground point at the frame centre (the principal point's ray met
//                with the ground), cam_lat, cam_lon = the ground point below the camera,
//                rel_alt_m = the camera's height above the ground, cam_alt_m = its height above
//                the ellipsoid (ground_altitude_m + rel_alt_m); angles as in camera_pose.h;
//   meta.csv     what a flight controller knows without GNSS: frame,rel_alt_m, and yaw_deg
//                (MetaOptions::heading), pitch_deg,roll_deg (MetaOptions::attitude);
//   camera.yaml  the intrinsics (width, height, fx, fy, cx, cy, k1, k2), for Camera::Load();
//   config.yaml  the fully resolved options, which reproduce the run with the same map;
//   map.tif      the degraded map, when MapDegradationOptions::IsActive().
// Frames never show area outside the map or in its holes: poses whose footprint would are drawn
// again (see FlightOptions::max_pose_tries). The same map, options and seed give the same bytes.
//
// The flight area's frame: a LocalEnu at the centre of the flight area (the map's WGS 84 extent,
// or FlightOptions::area within it). Paths are planned in it, inside the area shrunk by the
// largest distance from the camera's nadir point to its footprint (at altitude_max_m and
// max_tilt_deg); each frame's geometry then uses its own nadir frame (camera_pose.h).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/simulation/camera_pose.h"
#include "libglvl/simulation/simulation_options.h"
#include "libglvl/util/progress.h"

namespace glvl {

struct SimulatedFrame {
  int index = 0;
  std::string name;              // "frame_0000.jpg"
  CameraPose pose;               // the truth
  LatLon centre;                 // truth: ground point at the frame centre (truth.csv lat, lon)
  double camera_altitude_m = 0;  // truth.csv cam_alt_m
  FrameMeta meta;                // what meta.csv reports
  std::vector<uchar> jpeg;       // the frame as written to frames/
  cv::Mat image;                 // the same frame, decoded (BGR, 8-bit)
  // FlightOptions' gaps: recorded black (blackout), or not recorded at all (dropped: Simulate()
  // writes neither the image nor its rows).
  bool blackout = false;
  bool dropped = false;
};

struct SimulationReport {
  int frames = 0;             // frames rendered
  int poses_tried = 0;        // poses rendered or rejected
  int poses_off_map = 0;      // rejected: the footprint left the map
  int poses_on_holes = 0;     // rejected: the footprint touched a hole or no-data
  int positions_skipped = 0;  // path positions where every pose was rejected
  bool path_ended = false;    // the waypoints path ended before FlightOptions::frames
  double seconds = 0;         // wall-clock time of Simulate()
  // "50 frames, 61 poses tried (3 off the map, 8 over holes), 2 path positions skipped, 9.1 s".
  std::string BriefReport() const;
};

class FlightSimulator {
 public:
  // Validates the options (std::invalid_argument with IsValid()'s message), reads the waypoints
  // and plans the flight. Throws std::invalid_argument when the map (or the area) is too small
  // for a frame's footprint at altitude_max_m, naming the largest altitude that fits.
  FlightSimulator(const GeoMap& map, const SimulationOptions& options);
  ~FlightSimulator();
  FlightSimulator(const FlightSimulator&) = delete;
  FlightSimulator& operator=(const FlightSimulator&) = delete;

  const Camera& camera() const;
  const SimulationOptions& options() const;
  const SimulationReport& report() const;
  // The flight area's centre (origin of its LocalEnu) and the box, in metres east and north of
  // it, where the camera may be.
  const LatLon& area_centre() const;
  const cv::Rect2d& area_box() const;

  // Renders the next frame; false when FlightOptions::frames are done or the waypoints path has
  // ended. Throws std::runtime_error when max_skipped_positions consecutive path positions had
  // no valid pose (the footprint always left the map or touched a hole).
  bool Next(SimulatedFrame* frame);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The name of frame `index` of a flight of `frames` frames: "frame_0000.jpg" (more digits past
// 10000 frames).
std::string FrameName(int index, int frames);

// Runs a whole simulation into `output_dir` (created when missing; frames/frame_*.jpg left by an
// earlier run are removed) and writes the files listed above. `progress` is called after each
// frame with (frames done, frames planned).
SimulationReport Simulate(const GeoMap& map, const SimulationOptions& options,
                          const std::string& output_dir, const ProgressCallback& progress = {});

}  // namespace glvl
