#include "libglvl/simulation/flight_path.h"

#include <algorithm>
#include <cmath>

#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"

namespace glvl {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

double Azimuth(const cv::Point2d& direction) {
  const double azimuth = std::atan2(direction.x, direction.y) / kDegree;
  return azimuth < 0 ? azimuth + 360 : azimuth;
}

cv::Point2d Direction(double azimuth_deg) {
  return {std::sin(azimuth_deg * kDegree), std::cos(azimuth_deg * kDegree)};
}

bool Inside(const cv::Rect2d& box, const cv::Point2d& p) {
  return p.x >= box.x && p.x <= box.x + box.width && p.y >= box.y && p.y <= box.y + box.height;
}

cv::Point2d Clamp(const cv::Rect2d& box, const cv::Point2d& p) {
  return {std::clamp(p.x, box.x, box.x + box.width), std::clamp(p.y, box.y, box.y + box.height)};
}

// A polyline with arc-length lookup.
class Polyline {
 public:
  Polyline(std::vector<cv::Point2d> points, std::vector<std::optional<double>> altitudes)
      : points_(std::move(points)), altitudes_(std::move(altitudes)) {
    GLVL_CHECK(!points_.empty());
    lengths_.push_back(0);
    for (std::size_t i = 1; i < points_.size(); ++i) {
      lengths_.push_back(lengths_.back() + cv::norm(points_[i] - points_[i - 1]));
    }
  }
  double length() const { return lengths_.back(); }

  // The point at arc length `s` in [0, length()].
  PathPoint At(double s) const {
    PathPoint point;
    if (points_.size() == 1 || length() == 0) {
      point.east_north = points_.front();
      if (!altitudes_.empty()) point.altitude_m = altitudes_.front();
      return point;
    }
    std::size_t i = 1;
    while (i + 1 < points_.size() && lengths_[i] < s) ++i;
    // Skip zero-length segments (repeated points).
    while (i + 1 < points_.size() && lengths_[i] == lengths_[i - 1]) ++i;
    const double segment = lengths_[i] - lengths_[i - 1];
    const double t = segment > 0 ? std::clamp((s - lengths_[i - 1]) / segment, 0.0, 1.0) : 0.0;
    point.east_north = points_[i - 1] + t * (points_[i] - points_[i - 1]);
    point.track_deg = Azimuth(points_[i] - points_[i - 1]);
    if (!altitudes_.empty() && altitudes_[i - 1] && altitudes_[i]) {
      point.altitude_m = *altitudes_[i - 1] + t * (*altitudes_[i] - *altitudes_[i - 1]);
    } else if (!altitudes_.empty() && t == 0 && altitudes_[i - 1]) {
      point.altitude_m = altitudes_[i - 1];
    }
    return point;
  }

 private:
  std::vector<cv::Point2d> points_;
  std::vector<std::optional<double>> altitudes_;
  std::vector<double> lengths_;
};

// Samples a polyline every `spacing` metres; `back_and_forth` flies it in reverse after its end,
// without end.
class SampledPath : public FlightPath {
 public:
  SampledPath(Polyline line, double spacing, bool back_and_forth)
      : line_(std::move(line)), spacing_(spacing), back_and_forth_(back_and_forth) {}

  bool Next(cv::RNG&, PathPoint* point) override {
    const double s = index_ * spacing_;
    const double length = line_.length();
    if (!back_and_forth_ && s > length + 1e-9) return false;
    ++index_;
    if (!back_and_forth_ || length == 0) {
      last_ = line_.At(std::min(s, length));
    } else {
      const double m = std::fmod(s, 2 * length);
      if (m <= length) {
        last_ = line_.At(m);
      } else {
        last_ = line_.At(2 * length - m);
        last_.track_deg = std::fmod(last_.track_deg + 180, 360);
      }
    }
    *point = last_;
    return true;
  }
  PathPoint Retry(int, cv::RNG&) override { return last_; }
  void Accept(const PathPoint&) override {}

 private:
  Polyline line_;
  double spacing_;
  bool back_and_forth_;
  long index_ = 0;
  PathPoint last_;
};

class RandomWalkPath : public FlightPath {
 public:
  RandomWalkPath(const cv::Rect2d& box, double spacing, double turn_sigma_deg)
      : box_(box), spacing_(spacing), turn_sigma_(turn_sigma_deg) {}

  bool Next(cv::RNG& rng, PathPoint* point) override {
    if (!started_) {
      *point = RandomStart(rng);
      return true;
    }
    turn_ = 0.7 * turn_ + rng.gaussian(turn_sigma_);
    *point = Step(heading_ + turn_, rng);
    return true;
  }

  PathPoint Retry(int attempt, cv::RNG& rng) override {
    if (!started_) return RandomStart(rng);
    // Wider and wider turns; from the third try on, any direction.
    const double spread = std::min(180.0, 45.0 * attempt);
    return Step(heading_ + rng.uniform(-spread, spread), rng);
  }

  void Accept(const PathPoint& point) override {
    if (started_) turn_ = std::remainder(point.track_deg - heading_, 360.0);
    started_ = true;
    position_ = point.east_north;
    heading_ = point.track_deg;
  }

 private:
  PathPoint RandomStart(cv::RNG& rng) const {
    PathPoint point;
    point.east_north = {box_.x + rng.uniform(0.0, 1.0) * box_.width,
                        box_.y + rng.uniform(0.0, 1.0) * box_.height};
    point.track_deg = rng.uniform(0.0, 360.0);
    return point;
  }

  PathPoint Step(double heading, cv::RNG& rng) const {
    cv::Point2d next = position_ + spacing_ * Direction(heading);
    if (!Inside(box_, next)) {
      // Turn back inwards: towards the centre of the box, give or take 60 degrees.
      const cv::Point2d centre(box_.x + box_.width / 2, box_.y + box_.height / 2);
      heading = (centre == position_ ? heading + 180 : Azimuth(centre - position_)) +
                rng.uniform(-60.0, 60.0);
      next = Clamp(box_, position_ + spacing_ * Direction(heading));
    }
    PathPoint point;
    point.east_north = next;
    point.track_deg = next == position_ ? std::fmod(heading + 360, 360) : Azimuth(next - position_);
    return point;
  }

  cv::Rect2d box_;
  double spacing_;
  double turn_sigma_;
  bool started_ = false;
  cv::Point2d position_;
  double heading_ = 0;
  double turn_ = 0;
};

}  // namespace

std::vector<Waypoint> ReadWaypoints(const std::string& csv_path) {
  const CsvTable table = CsvTable::Read(csv_path);
  const int lat = table.Column({"lat", "latitude"});
  const int lon = table.Column({"lon", "longitude", "long", "lng"});
  const int alt = table.FindColumn({"alt_m", "alt", "rel_alt_m"});
  std::vector<Waypoint> waypoints;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    Waypoint waypoint;
    waypoint.position = {table.Number(row, lat), table.Number(row, lon)};
    GLVL_CHECK_ARG(std::abs(waypoint.position.lat) <= 90 && std::abs(waypoint.position.lon) <= 180,
                   csv_path << ":" << table.Line(row) << ": waypoint " << waypoint.position
                            << " is outside WGS 84 range");
    if (alt >= 0 && !table.Text(row, alt).empty()) {
      waypoint.altitude_m = table.Number(row, alt);
      GLVL_CHECK_ARG(*waypoint.altitude_m > 0,
                     csv_path << ":" << table.Line(row) << ": " << table.columns()[alt] << " = "
                              << *waypoint.altitude_m << ", must be > 0 (height above ground)");
    }
    waypoints.push_back(waypoint);
  }
  GLVL_CHECK_ARG(waypoints.size() >= 2,
                 csv_path << ": " << waypoints.size() << " waypoint(s), a path needs at least 2");
  return waypoints;
}

std::unique_ptr<FlightPath> MakeLawnmowerPath(const cv::Rect2d& box, double spacing,
                                              double line_spacing) {
  GLVL_CHECK(spacing > 0 && line_spacing > 0 && box.width >= 0 && box.height >= 0);
  // Lines along the longer side; `across` is the other side.
  const bool along_east = box.width >= box.height;
  const double across = along_east ? box.height : box.width;
  const int lines = across > 0 ? static_cast<int>(std::ceil(across / line_spacing - 1e-9)) + 1 : 1;
  std::vector<cv::Point2d> points;
  for (int i = 0; i < lines; ++i) {
    const double offset = lines == 1 ? across / 2 : across * i / (lines - 1);
    cv::Point2d start, end;
    if (along_east) {
      start = {box.x, box.y + box.height - offset};  // north to south, lines run west-east
      end = {box.x + box.width, start.y};
    } else {
      start = {box.x + offset, box.y + box.height};  // west to east, lines run north-south
      end = {start.x, box.y};
    }
    if (i % 2 == 1) std::swap(start, end);
    points.push_back(start);
    points.push_back(end);
  }
  return std::make_unique<SampledPath>(Polyline(points, {}), spacing, true);
}

std::unique_ptr<FlightPath> MakeRandomWalkPath(const cv::Rect2d& box, double spacing,
                                               double turn_sigma_deg) {
  GLVL_CHECK(spacing > 0 && box.width >= 0 && box.height >= 0);
  return std::make_unique<RandomWalkPath>(box, spacing, turn_sigma_deg);
}

std::unique_ptr<FlightPath> MakePolylinePath(const std::vector<cv::Point2d>& points,
                                             const std::vector<std::optional<double>>& altitudes,
                                             double spacing) {
  GLVL_CHECK(spacing > 0 && !points.empty());
  GLVL_CHECK(altitudes.empty() || altitudes.size() == points.size());
  return std::make_unique<SampledPath>(Polyline(points, altitudes), spacing, false);
}

}  // namespace glvl
