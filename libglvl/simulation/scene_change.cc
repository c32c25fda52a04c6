#include "libglvl/simulation/scene_change.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "libglvl/simulation/seeding.h"

namespace glvl {
namespace {

using simulation_internal::Stream;
using simulation_internal::StreamRng;

constexpr double kCellM = 100;
constexpr int kShift = 4;  // sub-pixel bits for cv::fillPoly

// Roof and car colours, BGR.
const cv::Scalar kRoofColours[] = {{50, 62, 150},   {48, 70, 112}, {62, 62, 68},  {168, 168, 172},
                                   {150, 140, 122}, {70, 96, 74},  {96, 110, 140}};
const cv::Scalar kCarColours[] = {{232, 232, 232}, {32, 32, 34},  {182, 182, 186},
                                  {40, 40, 178},   {150, 72, 40}, {110, 112, 118}};

cv::Scalar Vary(const cv::Scalar& colour, cv::RNG& rng) {
  const double factor = rng.uniform(0.88, 1.12);
  return {std::min(255.0, colour[0] * factor), std::min(255.0, colour[1] * factor),
          std::min(255.0, colour[2] * factor)};
}

ChangeRegion MakeRegion(const cv::Point2d& centre, const ChangeOptions& options, cv::RNG& rng) {
  ChangeRegion region;
  const double size =
      std::exp(rng.uniform(std::log(options.region_min_m), std::log(options.region_max_m) + 1e-12));
  const double angle = rng.uniform(0.0, CV_PI);
  const cv::Point2d along(std::cos(angle), std::sin(angle)), across(-along.y, along.x);
  region.recolour = rng.uniform(0.0, 1.0) < options.recolour_fraction;
  if (region.recolour) {
    // An irregular polygon (a field, a patch of gravel): 7 vertices around the centre.
    const int vertices = 7;
    const double aspect = rng.uniform(0.5, 1.0);
    for (int i = 0; i < vertices; ++i) {
      const double a = 2 * CV_PI * (i + rng.uniform(-0.3, 0.3)) / vertices;
      const double radius = size / 2 * rng.uniform(0.65, 1.0);
      region.outline.push_back(centre + radius * std::cos(a) * along +
                               radius * aspect * std::sin(a) * across);
    }
    const double light = rng.uniform(0.7, 1.35);
    region.gain = {light * rng.uniform(0.88, 1.12), light * rng.uniform(0.9, 1.1),
                   light * rng.uniform(0.88, 1.12)};
    return region;
  }
  // A rectangle: a car when small, else a roof, with a ridge along its length.
  const bool car = size < 6;
  const double length = size,
               width = size * (car ? rng.uniform(0.38, 0.45) : rng.uniform(0.45, 0.9));
  const cv::Point2d a = along * (length / 2), b = across * (width / 2);
  region.outline = {centre - a - b, centre + a - b, centre + a + b, centre - a + b};
  const cv::Scalar* palette = car ? kCarColours : kRoofColours;
  const int count = car ? 6 : 7;
  region.colour = Vary(palette[rng.uniform(0, count)], rng);
  if (!car) {
    region.has_ridge = true;
    region.second_outline = {centre - a, centre + a, centre + a + b, centre - a + b};
    region.second_colour = region.colour * rng.uniform(0.7, 0.9);
  }
  return region;
}

// Blends `colour` (or, for recolouring, the pixel times `gain`) into `image` inside `outline`
// (patch pixels), with anti-aliased edges.
void Fill(cv::Mat* image, const std::vector<cv::Point2d>& outline, bool recolour,
          const cv::Scalar& colour, const cv::Vec3d& gain) {
  cv::Rect2d bounds = cv::boundingRect(std::vector<cv::Point2f>(outline.begin(), outline.end()));
  const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(bounds.x)) - 1,
                                static_cast<int>(std::floor(bounds.y)) - 1,
                                static_cast<int>(std::ceil(bounds.width)) + 3,
                                static_cast<int>(std::ceil(bounds.height)) + 3) &
                       cv::Rect(0, 0, image->cols, image->rows);
  if (roi.empty()) return;
  cv::Mat alpha = cv::Mat::zeros(roi.size(), CV_8UC1);
  std::vector<cv::Point> points;
  for (const cv::Point2d& p : outline) {
    points.emplace_back(static_cast<int>(std::lround((p.x - roi.x) * (1 << kShift))),
                        static_cast<int>(std::lround((p.y - roi.y) * (1 << kShift))));
  }
  cv::fillPoly(alpha, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(255), cv::LINE_AA,
               kShift);
  cv::Mat target = (*image)(roi);
  for (int y = 0; y < roi.height; ++y) {
    const uchar* a = alpha.ptr<uchar>(y);
    cv::Vec3b* pixel = target.ptr<cv::Vec3b>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (a[x] == 0) continue;
      const double w = a[x] / 255.0;
      for (int c = 0; c < 3; ++c) {
        const double value = recolour ? pixel[x][c] * gain[c] : colour[c];
        pixel[x][c] = cv::saturate_cast<uchar>(pixel[x][c] * (1 - w) + value * w);
      }
    }
  }
}

}  // namespace

SceneChange::SceneChange(const GeoMap& map, const LocalEnu& area, const ChangeOptions& options,
                         int seed)
    : map_(map), area_(area), options_(options), seed_(seed) {
  cv::RNG rng = StreamRng(seed, Stream::kSeason);
  season_red_ = rng.uniform(0.85, 1.05);
  season_fade_ = rng.uniform(0.2, 0.4);
  season_light_ = rng.uniform(-0.1, 0.1);
}

std::vector<ChangeRegion> SceneChange::RegionsIn(const cv::Point2d& min,
                                                 const cv::Point2d& max) const {
  std::vector<ChangeRegion> regions;
  if (!has_regions()) return regions;
  // A region reaches at most region_max_m / 2 (and a little) beyond its cell's centre point.
  const double reach = options_.region_max_m;
  const auto cell = [](double metres) { return static_cast<long>(std::floor(metres / kCellM)); };
  const double expected = options_.regions_per_km2 * kCellM * kCellM / 1e6;
  for (long j = cell(min.y - reach); j <= cell(max.y + reach); ++j) {
    for (long i = cell(min.x - reach); i <= cell(max.x + reach); ++i) {
      cv::RNG rng = StreamRng(seed_, Stream::kChange, i, j);
      const int count = static_cast<int>(std::floor(expected)) +
                        (rng.uniform(0.0, 1.0) < expected - std::floor(expected) ? 1 : 0);
      for (int k = 0; k < count; ++k) {
        const cv::Point2d centre((i + rng.uniform(0.0, 1.0)) * kCellM,
                                 (j + rng.uniform(0.0, 1.0)) * kCellM);
        regions.push_back(MakeRegion(centre, options_, rng));
      }
    }
  }
  return regions;
}

void SceneChange::ApplyToPatch(const cv::Rect& window, cv::Mat* patch) const {
  if (!has_regions() || patch->empty()) return;
  CV_Assert(patch->type() == CV_8UC3);
  const double sx = static_cast<double>(window.width) / patch->cols;
  const double sy = static_cast<double>(window.height) / patch->rows;
  // The patch's outline on the ground, in the area frame.
  cv::Point2d min(1e300, 1e300), max(-1e300, -1e300);
  for (double fx : {0.0, 0.5, 1.0}) {
    for (double fy : {0.0, 0.5, 1.0}) {
      const cv::Point2d pixel(window.x - 0.5 + fx * window.width,
                              window.y - 0.5 + fy * window.height);
      const cv::Point2d en = area_.Forward(map_.PixelToWgs84(pixel));
      min = {std::min(min.x, en.x), std::min(min.y, en.y)};
      max = {std::max(max.x, en.x), std::max(max.y, en.y)};
    }
  }
  const auto to_patch = [&](const cv::Point2d& en) {
    const cv::Point2d pixel = map_.Wgs84ToPixel(area_.Reverse(en));
    return cv::Point2d((pixel.x - window.x + 0.5) / sx - 0.5,
                       (pixel.y - window.y + 0.5) / sy - 0.5);
  };
  for (const ChangeRegion& region : RegionsIn(min, max)) {
    const cv::Rect2d bounds =
        cv::boundingRect(std::vector<cv::Point2f>(region.outline.begin(), region.outline.end()));
    const bool near = bounds.x <= max.x && bounds.x + bounds.width >= min.x && bounds.y <= max.y &&
                      bounds.y + bounds.height >= min.y;
    if (!near) continue;
    std::vector<cv::Point2d> outline;
    for (const cv::Point2d& p : region.outline) outline.push_back(to_patch(p));
    Fill(patch, outline, region.recolour, region.colour, region.gain);
    if (region.has_ridge) {
      std::vector<cv::Point2d> half;
      for (const cv::Point2d& p : region.second_outline) half.push_back(to_patch(p));
      Fill(patch, half, false, region.second_colour, region.gain);
    }
  }
}

void SceneChange::ApplySeason(cv::Mat* image) const {
  if (!has_season() || image->empty()) return;
  CV_Assert(image->type() == CV_8UC3);
  const double amount = options_.season_shift;
  for (int y = 0; y < image->rows; ++y) {
    cv::Vec3b* row = image->ptr<cv::Vec3b>(y);
    for (int x = 0; x < image->cols; ++x) {
      double b = row[x][0], g = row[x][1], r = row[x][2];
      // Vegetation (green above red and blue) turns yellow-brown.
      const double vegetation = std::clamp((g - std::max(r, b)) / 40.0, 0.0, 1.0) * amount;
      r += (g * season_red_ - r) * vegetation;
      g *= 1 - 0.12 * vegetation;
      b *= 1 - 0.25 * vegetation;
      // Colours fade and the light changes a little.
      const double luma = 0.114 * b + 0.587 * g + 0.299 * r;
      const double keep = 1 - amount * season_fade_, light = 1 + amount * season_light_;
      row[x] = cv::Vec3b(cv::saturate_cast<uchar>((luma + (b - luma) * keep) * light),
                         cv::saturate_cast<uchar>((luma + (g - luma) * keep) * light),
                         cv::saturate_cast<uchar>((luma + (r - luma) * keep) * light));
    }
  }
}

}  // namespace glvl
