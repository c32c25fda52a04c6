#include "libglvl/simulation/frame_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_set>
#include <vector>

#include "libglvl/simulation/scene_change.h"
#include "libglvl/util/check.h"

namespace glvl {
namespace {

constexpr int kGrid = 9;        // homography fit on a kGrid x kGrid grid of frame pixels
constexpr int kEdgeSteps = 16;  // footprint outline: samples per frame edge
constexpr int kHoleCell = 8;    // map pixels per side of a remembered hole cell
constexpr double kMaxReadAreaInFrames = 4;

// The homography taking `from` to `to` (>= 4 exact correspondences): OpenCV's least-squares fit
// (normalised DLT, then Levenberg-Marquardt), in double precision.
cv::Matx33d FitHomography(const std::vector<cv::Point2d>& from,
                          const std::vector<cv::Point2d>& to) {
  GLVL_CHECK(from.size() == to.size() && from.size() >= 4);
  const cv::Mat h = cv::findHomography(from, to, 0);
  GLVL_CHECK(!h.empty());
  return cv::Matx33d(h) * (1.0 / h.at<double>(2, 2));
}

cv::Point2d Apply(const cv::Matx33d& h, const cv::Point2d& p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1);
  return {q[0] / q[2], q[1] / q[2]};
}

std::int64_t CellKey(std::int64_t cx, std::int64_t cy) { return (cx << 32) ^ (cy & 0xffffffff); }

// Smallest singular value of the 2 x 2 matrix with columns a, b.
double SmallestSingularValue(const cv::Point2d& a, const cv::Point2d& b) {
  const double p = a.dot(a), q = a.dot(b), r = b.dot(b);
  const double mean = (p + r) / 2, diff = std::sqrt(std::max(0.0, (p - r) * (p - r) / 4 + q * q));
  return std::sqrt(std::max(0.0, mean - diff));
}

// The read resolution, map pixels per read pixel in x and y (at least 1): the finest ground sample
// distance over the frame (metres per frame pixel, the smallest singular value of the local
// Jacobian over the grid's cells) in map pixels of the local size.
cv::Point2d ReadScale(const GeoMap& map, const Camera& camera,
                      const std::vector<cv::Point2d>& grid_ground,
                      const std::vector<cv::Point2d>& grid) {
  const double du = (camera.width - 1.0) / (kGrid - 1), dv = (camera.height - 1.0) / (kGrid - 1);
  double gsd = 1e300;
  for (int j = 0; j + 1 < kGrid; ++j) {
    for (int i = 0; i + 1 < kGrid; ++i) {
      const cv::Point2d& g = grid_ground[j * kGrid + i];
      const cv::Point2d a = (grid_ground[j * kGrid + i + 1] - g) * (1 / du);
      const cv::Point2d b = (grid_ground[(j + 1) * kGrid + i] - g) * (1 / dv);
      gsd = std::min(gsd, SmallestSingularValue(a, b));
    }
  }
  const cv::Point2d centre = grid[(kGrid / 2) * kGrid + kGrid / 2];
  const LatLon at = map.PixelToWgs84(centre);
  const double pixel_x_m = GeodesicDistance(at, map.PixelToWgs84(centre + cv::Point2d(1, 0)));
  const double pixel_y_m = GeodesicDistance(at, map.PixelToWgs84(centre + cv::Point2d(0, 1)));
  return {std::max(1.0, gsd / pixel_x_m), std::max(1.0, gsd / pixel_y_m)};
}

// The map window to read: the bounding box of `point_sets` (map pixels) grown by the margins,
// clipped to the map.
cv::Rect ReadWindow(const GeoMap& map,
                    std::initializer_list<const std::vector<cv::Point2d>*> point_sets,
                    double margin_x, double margin_y) {
  cv::Point2d low(1e300, 1e300), high(-1e300, -1e300);
  for (const std::vector<cv::Point2d>* points : point_sets) {
    for (const cv::Point2d& p : *points) {
      low = {std::min(low.x, p.x), std::min(low.y, p.y)};
      high = {std::max(high.x, p.x), std::max(high.y, p.y)};
    }
  }
  const int x0 = static_cast<int>(std::floor(low.x - margin_x));
  const int y0 = static_cast<int>(std::floor(low.y - margin_y));
  const int x1 = static_cast<int>(std::ceil(high.x + margin_x)) + 1;
  const int y1 = static_cast<int>(std::ceil(high.y + margin_y)) + 1;
  return cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, map.width(), map.height());
}

}  // namespace

struct FrameRenderer::Impl {
  GeoMap map;
  Camera camera;
  cv::Mat ideal;  // CV_32FC2: ideal normalised coordinates of every frame pixel
  std::vector<cv::Point2d> grid_ideal;     // row-major kGrid x kGrid
  std::vector<cv::Point2d> outline_ideal;  // frame outline (outer pixel centres), in order
  double max_ray_angle_deg = 0;
  std::unordered_set<std::int64_t> hole_cells;

  // Marks the cells that lie wholly in `window` and that `mask` (read from it) shows as all
  // no-data. Cells are in GDAL corner coordinates: cell (cx, cy) covers map pixels
  // [8 cx, 8 cx + 8) x [8 cy, 8 cy + 8).
  void RememberHoles(const cv::Rect& window, const cv::Mat& mask) {
    const double sx = static_cast<double>(window.width) / mask.cols;
    const double sy = static_cast<double>(window.height) / mask.rows;
    if (kHoleCell / sx < 1 || kHoleCell / sy < 1) return;
    const int cx0 = (window.x + kHoleCell - 1) / kHoleCell;
    const int cx1 = (window.x + window.width) / kHoleCell;
    const int cy0 = (window.y + kHoleCell - 1) / kHoleCell;
    const int cy1 = (window.y + window.height) / kHoleCell;
    for (int cy = cy0; cy < cy1; ++cy) {
      for (int cx = cx0; cx < cx1; ++cx) {
        // Patch pixels whose centres fall in the cell.
        const int u0 = static_cast<int>(std::ceil((cx * kHoleCell - window.x) / sx - 0.5));
        const int u1 = static_cast<int>(std::floor(((cx + 1) * kHoleCell - window.x) / sx - 0.5));
        const int v0 = static_cast<int>(std::ceil((cy * kHoleCell - window.y) / sy - 0.5));
        const int v1 = static_cast<int>(std::floor(((cy + 1) * kHoleCell - window.y) / sy - 0.5));
        const cv::Rect cell =
            cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1) & cv::Rect(0, 0, mask.cols, mask.rows);
        if (cell.empty() || cv::countNonZero(mask(cell)) > 0) continue;
        hole_cells.insert(CellKey(cx, cy));
      }
    }
  }

  // True when a remembered hole cell has its centre inside the footprint `outline` (map pixels).
  bool CoversKnownHole(const std::vector<cv::Point2d>& outline) const {
    if (hole_cells.empty()) return false;
    std::vector<cv::Point2f> polygon(outline.begin(), outline.end());
    const cv::Rect bounds = cv::boundingRect(polygon);
    for (int cy = bounds.y / kHoleCell; cy <= (bounds.y + bounds.height) / kHoleCell; ++cy) {
      for (int cx = bounds.x / kHoleCell; cx <= (bounds.x + bounds.width) / kHoleCell; ++cx) {
        if (!hole_cells.count(CellKey(cx, cy))) continue;
        // The cell's centre in glvl pixel coordinates.
        const cv::Point2f centre((cx + 0.5f) * kHoleCell - 0.5f, (cy + 0.5f) * kHoleCell - 0.5f);
        if (cv::pointPolygonTest(polygon, centre, false) >= 0) return true;
      }
    }
    return false;
  }
};

FrameRenderer::FrameRenderer(const GeoMap& map, const Camera& camera)
    : impl_(std::make_unique<Impl>(Impl{map, camera, {}, {}, {}, 0, {}})) {
  ThrowIfInvalid(camera);
  GLVL_CHECK_ARG(DistortionIsMonotonic(camera),
                 "camera distortion k1 = " << camera.k1 << ", k2 = " << camera.k2
                                           << " folds over inside the frame");
  Impl& m = *impl_;
  m.ideal.create(camera.height, camera.width, CV_32FC2);
  for (int v = 0; v < camera.height; ++v) {
    cv::Vec2f* row = m.ideal.ptr<cv::Vec2f>(v);
    for (int u = 0; u < camera.width; ++u) {
      const cv::Point2d p = PixelToNormalized(camera, {u + 0.0, v + 0.0});
      row[u] = cv::Vec2f(static_cast<float>(p.x), static_cast<float>(p.y));
    }
  }
  const double w = camera.width - 1, h = camera.height - 1;
  for (int j = 0; j < kGrid; ++j) {
    for (int i = 0; i < kGrid; ++i) {
      const cv::Point2d pixel(w * i / (kGrid - 1), h * j / (kGrid - 1));
      m.grid_ideal.push_back(PixelToNormalized(camera, pixel));
    }
  }
  // The outline in order (top, right, bottom, left edges), as a polygon.
  const cv::Point2d corners[5] = {{0, 0}, {w, 0}, {w, h}, {0, h}, {0, 0}};
  for (int edge = 0; edge < 4; ++edge) {
    for (int k = 0; k < kEdgeSteps; ++k) {
      const double t = static_cast<double>(k) / kEdgeSteps;
      m.outline_ideal.push_back(
          PixelToNormalized(camera, corners[edge] + t * (corners[edge + 1] - corners[edge])));
    }
  }
  for (const cv::Point2d& p : m.outline_ideal) {
    m.max_ray_angle_deg =
        std::max(m.max_ray_angle_deg, std::atan(std::hypot(p.x, p.y)) * 180 / CV_PI);
  }
}

FrameRenderer::~FrameRenderer() = default;

const Camera& FrameRenderer::camera() const { return impl_->camera; }
double FrameRenderer::max_ray_angle_deg() const { return impl_->max_ray_angle_deg; }

RenderStatus FrameRenderer::Render(const CameraPose& pose, const SceneChange* change,
                                   cv::Mat* image, RenderStats* stats) {
  Impl& m = *impl_;
  image->release();
  if (stats) *stats = RenderStats();
  const PoseGeometry geometry(m.camera, pose);
  const double max_x = m.map.width() - 1.0, max_y = m.map.height() - 1.0;
  // Exact map pixels of the outline and the grid; every one must lie on the raster.
  const auto to_map = [&](const std::vector<cv::Point2d>& ideal, std::vector<cv::Point2d>* ground,
                          std::vector<cv::Point2d>* pixels) {
    for (const cv::Point2d& p : ideal) {
      const std::optional<cv::Point2d> g = geometry.NormalizedToGround(p);
      if (!g) return false;
      const cv::Point2d pixel = m.map.Wgs84ToPixel(geometry.enu().Reverse(*g));
      if (!(pixel.x >= 0 && pixel.y >= 0 && pixel.x <= max_x && pixel.y <= max_y)) return false;
      if (ground) ground->push_back(*g);
      pixels->push_back(pixel);
    }
    return true;
  };
  std::vector<cv::Point2d> outline, grid, grid_ground;
  if (!to_map(m.outline_ideal, nullptr, &outline) || !to_map(m.grid_ideal, &grid_ground, &grid)) {
    return RenderStatus::kOffMap;
  }
  if (m.CoversKnownHole(outline)) return RenderStatus::kHole;

  const cv::Matx33d map_from_ideal = FitHomography(m.grid_ideal, grid);
  double residual = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    residual = std::max(residual, cv::norm(Apply(map_from_ideal, m.grid_ideal[i]) - grid[i]));
  }

  const cv::Point2d scale = ReadScale(m.map, m.camera, grid_ground, grid);
  double sx = scale.x, sy = scale.y;
  const cv::Rect window = ReadWindow(m.map, {&outline, &grid}, 2 * sx + 2, 2 * sy + 2);
  GLVL_CHECK(!window.empty());
  cv::Size size(std::max(1, static_cast<int>(std::ceil(window.width / sx))),
                std::max(1, static_cast<int>(std::ceil(window.height / sy))));
  const double limit = kMaxReadAreaInFrames * m.camera.width * m.camera.height;
  if (size.area() > limit) {
    const double shrink = std::sqrt(size.area() / limit);
    size = {std::max(1, static_cast<int>(size.width / shrink)),
            std::max(1, static_cast<int>(size.height / shrink))};
  }
  sx = static_cast<double>(window.width) / size.width;
  sy = static_cast<double>(window.height) / size.height;
  if (stats) *stats = {window, size, residual};

  MapPatch patch = m.map.Read(window, size);
  if (static_cast<std::size_t>(cv::countNonZero(patch.mask)) < patch.mask.total()) {
    m.RememberHoles(window, patch.mask);
  }
  // GeoMap::Read: patch pixel u is centred on map pixel window.x + (u + 0.5) sx - 0.5.
  const cv::Matx33d patch_from_map(1 / sx, 0, (0.5 - window.x) / sx - 0.5, 0, 1 / sy,
                                   (0.5 - window.y) / sy - 0.5, 0, 0, 1);
  cv::Mat sample_at;
  cv::perspectiveTransform(m.ideal, sample_at, patch_from_map * map_from_ideal);

  cv::Mat valid, sampled_valid;
  cv::erode(patch.mask, valid, cv::Mat::ones(3, 3, CV_8UC1), {-1, -1}, 1, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  cv::remap(valid, sampled_valid, sample_at, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  double lowest = 0;
  cv::minMaxLoc(sampled_valid, &lowest);
  if (lowest < 255) return RenderStatus::kHole;

  cv::Mat colour = patch.image;
  if (colour.channels() == 1) cv::cvtColor(patch.image, colour, cv::COLOR_GRAY2BGR);
  if (change) change->ApplyToPatch(window, &colour);
  cv::remap(colour, *image, sample_at, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return RenderStatus::kOk;
}

}  // namespace glvl
