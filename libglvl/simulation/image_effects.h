// Image formation after the perspective view: scene light, lens, sensor and encoding.
//
// ApplyImaging() works in linear light (the map's 8-bit values are taken as sRGB-like, gamma
// 2.2) and applies, in this order, each effect that ImagingOptions turns on:
//   scene   soft cloud shadows (darkening), haze (blend towards a pale sky colour);
//   lens    defocus (Gaussian blur), motion blur (line kernel), vignetting;
//   sensor  exposure gain, white balance, shot and read noise;
//   output  tone curve (gamma), saturation, 8-bit quantisation.
// Amounts are drawn from `rng` (the simulator seeds it from the seed and the frame index). Every
// OpenCV call used computes each pixel independently or draws random numbers sequentially, so
// the result does not depend on the number of threads.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "libglvl/simulation/simulation_options.h"

namespace glvl {

// The frame `image` (BGR, 8-bit) as the camera records it. Returns a copy when every effect is
// off.
cv::Mat ApplyImaging(const cv::Mat& image, const ImagingOptions& options, cv::RNG& rng);

// JPEG bytes of `image` at `quality` (1..100), baseline, no metadata: the same image gives the
// same bytes. Throws std::runtime_error when encoding fails.
std::vector<uchar> EncodeJpeg(const cv::Mat& image, int quality);

}  // namespace glvl
