// Conformance checks that every Detector plugin must pass, whatever its method (hand-crafted or
// learned), so that the matcher and the localizer can rely on the same contract.
//
//   TEST_CASE("sift passes the detector conformance checks") {
//     CHECK(CheckDetectorConformance(*detector).empty());
//   }
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/detector.h"

namespace glvl {

// Runs `detector` on generated images and returns one message per failed check, each starting with
// the detector's name; empty when it conforms. The checks:
//  - it finds keypoints (at least 10) on a textured image, inside the image bounds, with finite
//    coordinates;
//  - features.norm is detector.Norm(), with exactly one descriptor row per keypoint, of the type
//  the
//    norm implies, finite, and of the same width on every image;
//  - it is deterministic: the same input twice gives identical keypoints and descriptors;
//  - it respects the mask: no keypoint lies in a pixel where the mask is 0, an all-zero mask gives
//    nothing and an all-nonzero mask gives the same as no mask;
//  - a blank (constant) image, and tiny images, give valid output (zero features when blank)
//    without throwing;
//  - an image that is a view into a larger one (not continuous) gives the same as its copy, and the
//    input image is left unchanged;
//  - invalid input (empty image, colour or non-8-bit image, mask of the wrong size or type) throws
//    std::invalid_argument.
std::vector<std::string> CheckDetectorConformance(const Detector& detector);

// For a plugin that may be called from several threads (detector.h): runs `detector` on four
// generated images of `size` one after the other, then on the same four from four threads at
// once, and returns one message per image whose keypoints or descriptors differ; empty when
// they are identical.
std::vector<std::string> CheckConcurrentDetection(const Detector& detector, cv::Size size);

// A textured 8-bit gray test image: random filled rectangles, circles and lines on a gradient,
// lightly blurred. The same size and seed always give the same image.
cv::Mat MakeShapesImage(cv::Size size, std::uint64_t seed);

}  // namespace glvl
