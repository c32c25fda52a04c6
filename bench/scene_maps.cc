// The maps of the benchmark's scaling study: the turku tiles degraded to 1 m/px, and mosaics of
// it with mirrored, rolled, graded copies.
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>

#include "bench/scene_files.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/raster_writer.h"
#include "libglvl/simulation/map_degradation.h"
#include "libglvl/util/check.h"

namespace glvl::bench {
namespace {

namespace fs = std::filesystem;

// A copy of the map that no rotation-invariant feature confuses with the original: mirrored
// (a reflection is never a rotation), rolled cyclically by a random offset (so that patches cut
// different content) and colour graded. Seeded by `seed`.
void MakeDistinctCopy(const cv::Mat& image, const cv::Mat& mask, std::uint64_t seed,
                      cv::Mat* copy_image, cv::Mat* copy_mask) {
  cv::RNG rng(seed);
  const int flip = rng.uniform(0, 2);  // 0: upside down, 1: left-right
  cv::Mat flipped, flipped_mask;
  cv::flip(image, flipped, flip);
  cv::flip(mask, flipped_mask, flip);
  const int dx = rng.uniform(0, image.cols), dy = rng.uniform(0, image.rows);
  const auto roll = [dx, dy](const cv::Mat& in) {
    cv::Mat out(in.size(), in.type());
    for (int y = 0; y < in.rows; ++y) {
      const int sy = (y + dy) % in.rows;
      for (int x = 0; x < in.cols; ++x) {
        const int sx = (x + dx) % in.cols;
        std::memcpy(out.ptr(y, x), in.ptr(sy, sx), in.elemSize());
      }
    }
    return out;
  };
  *copy_mask = roll(flipped_mask);
  cv::Mat rolled = roll(flipped);
  // Colour grade: per-channel gain, gamma and offset.
  double gain[3];
  for (double& g : gain) g = rng.uniform(0.8, 1.2);
  const double gamma = rng.uniform(0.75, 1.33);
  const double offset = rng.uniform(-20.0, 20.0);
  cv::Mat lut(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) {
    for (int c = 0; c < 3; ++c) {
      const double graded = 255.0 * std::pow(v / 255.0, 1.0 / gamma) * gain[c] + offset;
      lut.at<cv::Vec3b>(0, v)[c] = cv::saturate_cast<uchar>(graded);
    }
  }
  GLVL_CHECK(rolled.type() == CV_8UC3);
  cv::LUT(rolled, lut, *copy_image);
}

}  // namespace

void WriteDegraded(const SuiteOptions& options) {
  const std::string path = DegradedMapPath(options);
  const std::string marker = path + ".txt";
  MapDegradationOptions degradation;
  degradation.resolution_m = 1.0;
  const std::string signature = "turku tiles degraded: resolution_m 1, no blur, no colour grade\n";
  if (fs::exists(path) && fs::exists(marker) && ReadText(marker) == signature) return;
  fs::create_directories(fs::path(path).parent_path());
  std::cerr << "glvl-bench: writing " << path << " (turku map at 1 m/px)\n";
  WriteDegradedMap(GeoMap::Open(TurkuTiles(options)), degradation, path);
  WriteText(marker, signature);
}

// The n x n mosaic: the 1 m/px map once, unchanged and with its own georeference, at cell
// (n / 2, n / 2), and n^2 - 1 distinct copies around it.
void WriteMosaic(const SuiteOptions& options, int n) {
  const std::string path = MosaicPath(options, n * n);
  const std::string marker = path + ".txt";
  const std::string signature = GLVL_MESSAGE(
      "mosaic " << n << "x" << n << " of turku-1m.tif; original at cell (" << n / 2 << ", " << n / 2
                << "); copies mirrored, rolled and graded, seeds 1000 + n * 100 + cell\n");
  if (fs::exists(path) && fs::exists(marker) && ReadText(marker) == signature) return;
  std::cerr << "glvl-bench: writing " << path << " (" << n << " x " << n << " copies)\n";
  const GeoMap map = GeoMap::Open(DegradedMapPath(options));
  const MapPatch whole = map.Read(cv::Rect(0, 0, map.width(), map.height()));
  GLVL_CHECK(whole.image.type() == CV_8UC3);
  const int w = map.width(), h = map.height();
  cv::Mat image(n * h, n * w, CV_8UC3, cv::Scalar::all(0));
  cv::Mat mask(n * h, n * w, CV_8UC1, cv::Scalar(0));
  const int origin_row = n / 2, origin_col = n / 2;
  for (int row = 0; row < n; ++row) {
    for (int col = 0; col < n; ++col) {
      const cv::Rect cell(col * w, row * h, w, h);
      if (row == origin_row && col == origin_col) {
        whole.image.copyTo(image(cell));
        whole.mask.copyTo(mask(cell));
        continue;
      }
      cv::Mat copy_image, copy_mask;
      MakeDistinctCopy(whole.image, whole.mask, 1000 + n * 100 + row * n + col, &copy_image,
                       &copy_mask);
      copy_image.copyTo(image(cell));
      copy_mask.copyTo(mask(cell));
    }
  }
  std::array<double, 6> g = map.geo_transform().gdal();
  GLVL_CHECK_ARG(g[2] == 0 && g[4] == 0, path << ": the 1 m/px map is not north-up");
  g[0] -= origin_col * w * g[1];
  g[3] -= origin_row * h * g[5];
  WriteGeoTiff(path, image, GeoTransform::FromGdal(g), map.crs().Wkt(), mask);
  WriteText(marker, signature);
}

}  // namespace glvl::bench
