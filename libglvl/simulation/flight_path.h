// Flight paths: nominal camera positions over the flight area, one per frame.
//
// Positions are (east, north) metres in the flight area's LocalEnu frame (origin at the area
// centre). A path proposes a position with Next(); the simulator tries poses there and, when
// every pose fails (the footprint leaves the map or touches a hole), asks Retry() for another
// candidate or skips the position; Accept() tells the path which candidate was flown, so that a
// random walk continues from it.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "libglvl/georef/geodesy.h"

namespace glvl {

// A point of a waypoints CSV.
struct Waypoint {
  LatLon position;
  std::optional<double> altitude_m;  // height above ground (alt_m), when the CSV gives one
};

// Reads a waypoints CSV: columns lat and lon (WGS 84 degrees; also latitude, longitude, long)
// and optionally alt_m (also alt, rel_alt_m). Throws std::invalid_argument naming the file, line
// and column for a missing column, a bad number, a coordinate out of range, a non-positive alt_m
// or fewer than two points; std::runtime_error when the file cannot be read.
std::vector<Waypoint> ReadWaypoints(const std::string& csv_path);

struct PathPoint {
  cv::Point2d east_north;            // metres in the flight area frame
  double track_deg = 0;              // direction of flight, clockwise from the frame's north
  std::optional<double> altitude_m;  // prescribed height above ground (waypoints with alt_m)
};

class FlightPath {
 public:
  virtual ~FlightPath() = default;
  // The next nominal position; false when the path has ended.
  virtual bool Next(cv::RNG& rng, PathPoint* point) = 0;
  // Another candidate for the position last proposed, for retry `attempt` (>= 1). Paths that
  // follow fixed lines return the same point (the simulator then varies altitude and attitude).
  virtual PathPoint Retry(int attempt, cv::RNG& rng) = 0;
  // The candidate that was flown.
  virtual void Accept(const PathPoint& point) = 0;
};

// Parallel lines along the longer side of `box` (east, north, width, height in metres), at most
// `line_spacing` apart, joined at their ends; frames every `spacing` metres; flown back and
// forth without end.
std::unique_ptr<FlightPath> MakeLawnmowerPath(const cv::Rect2d& box, double spacing,
                                              double line_spacing);

// A smooth random walk inside `box`: the heading turns at a rate that itself changes by
// N(0, turn_sigma_deg) per frame; at the edge of the box the walk turns back inwards; a retry
// tries another direction (or, before the first frame, another start).
std::unique_ptr<FlightPath> MakeRandomWalkPath(const cv::Rect2d& box, double spacing,
                                               double turn_sigma_deg);

// The polyline through `points` (east, north metres), sampled every `spacing` metres from the
// first point; ends after the last point. `altitudes` (one per point, or empty) are interpolated
// along segments whose two ends have one.
std::unique_ptr<FlightPath> MakePolylinePath(const std::vector<cv::Point2d>& points,
                                             const std::vector<std::optional<double>>& altitudes,
                                             double spacing);

}  // namespace glvl
