// Synthetic correspondences with known truth for the estimator tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "libglvl/estimators/homography.h"

namespace glvl::test {

constexpr double kPi = 3.14159265358979323846;

// The drone frame of the synthetic view, in pixels.
constexpr double kFrameWidth = 1280;
constexpr double kFrameHeight = 960;

// A similarity that turns content clockwise on screen (x right, y down) by `degrees`, scales it by
// `scale`, then translates it by (tx, ty).
inline cv::Matx33d ClockwiseSimilarity(double degrees, double scale, double tx, double ty) {
  const double c = std::cos(degrees * kPi / 180) * scale;
  const double s = std::sin(degrees * kPi / 180) * scale;
  return cv::Matx33d(c, -s, tx, s, c, ty, 0, 0, 1);
}

// A realistic map_from_frame: the frame centre goes to map pixel (2400, 1700), the content is
// turned 35 degrees clockwise and scaled by 0.3 (map GSD / frame GSD), and a camera tilt makes the
// scale vary by about +-18% across the frame.
inline cv::Matx33d TrueMapFromFrame() {
  const cv::Matx33d centre(1, 0, -kFrameWidth / 2, 0, 1, -kFrameHeight / 2, 0, 0, 1);
  const cv::Matx33d tilt(1, 0, 0, 0, 1, 0, 2e-4, -1e-4, 1);
  cv::Matx33d h = ClockwiseSimilarity(35, 0.3, 2400, 1700) * tilt * centre;
  return h * (1.0 / h(2, 2));
}

struct Correspondences {
  std::vector<cv::Point2d> source;  // frame pixels
  std::vector<cv::Point2d> target;  // map pixels
  std::vector<char> is_inlier;      // the truth
};

// `count` correspondences under `truth`, a fraction `outlier_ratio` of them outliers (their target
// uniform in a 800 px square around the frame's footprint), the others with Gaussian noise of
// `noise_px` (>= 0) per target coordinate. Source points are uniform over the frame.
inline Correspondences MakeCorrespondences(int count, double outlier_ratio, double noise_px,
                                           unsigned seed,
                                           const cv::Matx33d& truth = TrueMapFromFrame()) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> x(0, kFrameWidth);
  std::uniform_real_distribution<double> y(0, kFrameHeight);
  std::uniform_real_distribution<double> box(-400, 400);
  // std::normal_distribution requires a positive deviation; noise_px = 0 means exact targets.
  std::normal_distribution<double> noise(0, noise_px > 0 ? noise_px : 1);
  const cv::Point2d centre = ApplyHomography(truth, {kFrameWidth / 2, kFrameHeight / 2});
  const int outliers = static_cast<int>(std::lround(count * outlier_ratio));
  Correspondences result;
  for (int i = 0; i < count; ++i) {
    const cv::Point2d source(x(random), y(random));
    const bool inlier = i >= outliers;
    cv::Point2d target;
    if (inlier) {
      target = ApplyHomography(truth, source);
      if (noise_px > 0) {
        target.x += noise(random);
        target.y += noise(random);
      }
    } else {
      target = centre + cv::Point2d(box(random), box(random));
    }
    result.source.push_back(source);
    result.target.push_back(target);
    result.is_inlier.push_back(inlier ? 1 : 0);
  }
  // Interleave inliers and outliers, as matches come.
  std::vector<int> order(count);
  for (int i = 0; i < count; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), random);
  Correspondences shuffled;
  for (int i : order) {
    shuffled.source.push_back(result.source[i]);
    shuffled.target.push_back(result.target[i]);
    shuffled.is_inlier.push_back(result.is_inlier[i]);
  }
  return shuffled;
}

// The largest distance between a and b over a 5 x 5 grid spanning the frame.
inline double MaxGridError(const cv::Matx33d& a, const cv::Matx33d& b) {
  double worst = 0;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      const cv::Point2d p(kFrameWidth * i / 4, kFrameHeight * j / 4);
      worst = std::max(worst, cv::norm(ApplyHomography(a, p) - ApplyHomography(b, p)));
    }
  }
  return worst;
}

// The mean of that distance over the grid.
inline double MeanGridError(const cv::Matx33d& a, const cv::Matx33d& b) {
  double sum = 0;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      const cv::Point2d p(kFrameWidth * i / 4, kFrameHeight * j / 4);
      sum += cv::norm(ApplyHomography(a, p) - ApplyHomography(b, p));
    }
  }
  return sum / 25;
}

}  // namespace glvl::test
