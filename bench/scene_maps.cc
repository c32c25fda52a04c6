// The maps the benchmark writes (a scene's map_from, bench/scenes.yaml): a map degraded (the turku
// tiles at 1 m/px), and mosaics of one with mirrored, rolled, graded copies (the scaling study).
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <sstream>

#include "bench/scene_maps.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/raster_writer.h"
#include "libglvl/simulation/map_degradation.h"
#include "libglvl/util/check.h"
#include "libglvl/util/options.h"

namespace glvl::bench {

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  GLVL_CHECK_IO(out.good(), "cannot write '" << path << "'");
}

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

void WriteDegraded(const std::string& source, const MapDegradationOptions& degradation,
                   const std::string& path) {
  const std::string marker = path + ".txt";
  const std::string signature =
      "degraded from: " + source + "\n" + WriteOptions(degradation).ToYaml();
  if (fs::exists(path) && fs::exists(marker) && ReadText(marker) == signature) return;
  fs::create_directories(fs::path(path).parent_path());
  std::cerr << "glvl-bench: writing " << path << " (" << source << " degraded)\n";
  WriteDegradedMap(GeoMap::Open(source), degradation, path);
  WriteText(marker, signature);
}

// The n x n mosaic: the map once, unchanged and with its own georeference, at cell (n / 2, n / 2),
// and n^2 - 1 distinct copies around it.
void WriteMosaic(const std::string& source, int copies, const std::string& path) {
  const int n = static_cast<int>(std::lround(std::sqrt(copies)));
  GLVL_CHECK_ARG(n >= 2 && n * n == copies,
                 path << ": a mosaic of " << copies << " copies; the copies must be a square >= 4");
  const std::string marker = path + ".txt";
  const std::string signature = GLVL_MESSAGE(
      "mosaic " << n << "x" << n << " of " << fs::path(source).filename().string()
                << "; original at cell (" << n / 2 << ", " << n / 2
                << "); copies mirrored, rolled and graded, seeds 1000 + n * 100 + cell\n");
  // Current while made the same way and after its source (a degraded map written again).
  if (fs::exists(path) && fs::exists(marker) && ReadText(marker) == signature &&
      fs::last_write_time(path) >= fs::last_write_time(source)) {
    return;
  }
  std::cerr << "glvl-bench: writing " << path << " (" << n << " x " << n << " copies)\n";
  const GeoMap map = GeoMap::Open(source);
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
  GLVL_CHECK_ARG(g[2] == 0 && g[4] == 0, source << ": not north-up, so no mosaic of it");
  g[0] -= origin_col * w * g[1];
  g[3] -= origin_row * h * g[5];
  WriteGeoTiff(path, image, GeoTransform::FromGdal(g), map.crs().Wkt(), mask);
  WriteText(marker, signature);
}

}  // namespace glvl::bench
