// Features: the keypoints and descriptors that a Detector finds in one image.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

namespace glvl {

// How descriptors are compared; the matcher picks its distance from this, as OpenCV's
// DescriptorMatcher::create("BruteForce-Hamming") does.
enum class DescriptorNorm {
  kL2,       // Euclidean distance between CV_32F rows (SIFT, RootSIFT, learned float descriptors)
  kHamming,  // number of differing bits between CV_8U rows (ORB, BRIEF, AKAZE binary)
};

// "L2" or "Hamming", for messages.
const char* DescriptorNormName(DescriptorNorm norm);

// Keypoints and their descriptors.
//
// Keypoint coordinates use OpenCV's pixel convention: (0, 0) is the centre of the top-left pixel,
// so a keypoint at (x, y) lies in pixel (cvRound(x), cvRound(y)) and the image spans
// [-0.5, cols - 0.5) x [-0.5, rows - 0.5). (GDAL puts (0, 0) at the top-left corner of that pixel;
// georef converts between the two at one boundary.)
struct Features {
  std::vector<cv::KeyPoint> keypoints;
  // One row per keypoint, in the same order: CV_32F for kL2, CV_8U for kHamming. With no
  // keypoints it has zero rows.
  cv::Mat descriptors;
  DescriptorNorm norm = DescriptorNorm::kL2;
  // The part of the keypoints' coordinate plane that the image covers, in the same pixels: an
  // image's own features cover (-0.5, -0.5, cols, rows) (FinishDetection() sets it), a map
  // patch's features its window in map pixels (PatchIndex). A learned matcher normalises
  // keypoint positions by it (LightGlue); empty (the default) when unknown.
  cv::Rect2d extent;

  std::size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
};

// The descriptor element type that `norm` implies: CV_32F for kL2, CV_8U for kHamming.
int DescriptorType(DescriptorNorm norm);

// The first `count` features of `features` (all when it has fewer): the strongest, as detectors
// return them strongest first. The descriptors are a view of the same rows.
Features FirstFeatures(const Features& features, std::size_t count);

}  // namespace glvl
