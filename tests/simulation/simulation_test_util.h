// Synthetic maps and small flights for the simulation tests.
#pragma once

#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/raster_writer.h"
#include "libglvl/simulation/simulation_options.h"
#include "tests/test_util.h"

namespace glvl::test {

// A textured colour image: blurred seeded noise at two scales plus gradients, values in
// [30, 225] so that a black (no-data) pixel in a frame stands out.
inline cv::Mat TexturedImage(int width, int height, int seed = 3) {
  cv::RNG rng(seed);
  cv::Mat coarse(height / 16 + 2, width / 16 + 2, CV_32FC3), fine(height, width, CV_32FC3);
  rng.fill(coarse, cv::RNG::UNIFORM, 0.0, 1.0);
  rng.fill(fine, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::resize(coarse, coarse, {width, height}, 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(fine, fine, {0, 0}, 1.5);
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const cv::Vec3f c = coarse.at<cv::Vec3f>(y, x), f = fine.at<cv::Vec3f>(y, x);
      cv::Vec3b& out = image.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) {
        const double v = 0.45 * c[k] + 2.0 * (f[k] - 0.5) + 0.3 * (k == 0 ? x : y) / width + 0.1;
        out[k] = cv::saturate_cast<uchar>(30 + 195 * std::clamp(v, 0.0, 1.0));
      }
    }
  }
  return image;
}

enum class MapCrs { kUtm, kGeographic };

// A 600 x 600 px map near Turku: UTM 34N at 0.5 m/px, or EPSG:4326 at about 0.55 m/px.
// `holes`: two rectangles of no-data and a 20 px no-data border (alpha band).
inline std::string WriteSyntheticMap(const TempDir& dir, MapCrs crs, bool holes = false,
                                     const std::string& name = "map.tif") {
  const int size = 600;
  const cv::Mat image = TexturedImage(size, size);
  cv::Mat mask;
  if (holes) {
    mask = cv::Mat(size, size, CV_8UC1, cv::Scalar(255));
    mask.rowRange(0, 20).setTo(0);
    mask.rowRange(size - 20, size).setTo(0);
    mask.colRange(0, 20).setTo(0);
    mask.colRange(size - 20, size).setTo(0);
    mask(cv::Rect(150, 200, 120, 90)).setTo(0);
    mask(cv::Rect(380, 330, 70, 140)).setTo(0);
  }
  const std::string path = dir.File(name);
  if (crs == MapCrs::kUtm) {
    WriteGeoTiff(path, image, GeoTransform::NorthUp(500000, 6700300, 500300, 6700000, size, size),
                 "EPSG:32634", mask);
  } else {
    WriteGeoTiff(path, image, GeoTransform::NorthUp(22.46, 60.41, 22.466, 60.407, size, size),
                 "EPSG:4326", mask);
  }
  return path;
}

// Small, fast, effect-free flights over a synthetic map: 160 x 120 frames at 30-40 m.
inline SimulationOptions SmallCleanOptions() {
  Config config = SimulationPreset("clean");
  SimulationOptions options = SimulationOptions::FromConfig(config);
  options.camera.width = 160;
  options.camera.height = 120;
  options.flight.altitude_min_m = 30;
  options.flight.altitude_max_m = 40;
  options.flight.frames = 8;
  options.imaging.jpeg_quality = 100;
  return options;
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// Bilinear sample of `image` (CV_8UC3) at glvl pixel `p`.
inline cv::Vec3d Bilinear(const cv::Mat& image, const cv::Point2d& p) {
  const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
  const double fx = p.x - x, fy = p.y - y;
  cv::Vec3d value(0, 0, 0);
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const int cx = std::clamp(x + dx, 0, image.cols - 1),
                cy = std::clamp(y + dy, 0, image.rows - 1);
      const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      const cv::Vec3b v = image.at<cv::Vec3b>(cy, cx);
      value += w * cv::Vec3d(v[0], v[1], v[2]);
    }
  }
  return value;
}

}  // namespace glvl::test
