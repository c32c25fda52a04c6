#include "libglvl/feature/detector.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "libglvl/util/check.h"

namespace glvl {

namespace {

// "CV_8UC3 640x480", for messages.
std::string Describe(const cv::Mat& mat) {
  return GLVL_MESSAGE(cv::typeToString(mat.type()) << " " << mat.cols << "x" << mat.rows);
}

}  // namespace

Registry<Detector>& DetectorRegistry() {
  static Registry<Detector> registry("detector");
  return registry;
}

void CheckDetectorInput(const cv::Mat& image, const cv::Mat& mask) {
  GLVL_CHECK_ARG(!image.empty(), "Detect: the image is empty");
  GLVL_CHECK_ARG(image.type() == CV_8UC1 && image.dims == 2,
                 "Detect: expected an 8-bit single-channel image (CV_8UC1), got "
                     << Describe(image) << "; convert colour images to gray first");
  if (mask.empty()) return;
  GLVL_CHECK_ARG(mask.type() == CV_8UC1 && mask.dims == 2 && mask.size() == image.size(),
                 "Detect: the mask must be empty or CV_8UC1 of the image's size "
                     << image.cols << "x" << image.rows << ", got " << Describe(mask));
}

cv::Point KeypointPixel(const cv::KeyPoint& keypoint) {
  return cv::Point(cvRound(keypoint.pt.x), cvRound(keypoint.pt.y));
}

bool StrongerKeypoint(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
  if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
  if (a.size != b.size) return a.size < b.size;
  if (a.angle != b.angle) return a.angle < b.angle;
  if (a.octave != b.octave) return a.octave < b.octave;
  return a.class_id < b.class_id;
}

Features FinishDetection(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                         DescriptorNorm norm, cv::Size image_size, const cv::Mat& mask,
                         int max_features) {
  const int type = DescriptorType(norm);
  GLVL_CHECK(max_features >= 0);
  GLVL_CHECK(mask.empty() || mask.size() == image_size);
  GLVL_CHECK(keypoints.empty() || (descriptors.rows == static_cast<int>(keypoints.size()) &&
                                   descriptors.type() == type));

  const cv::Rect bounds(cv::Point(0, 0), image_size);
  std::vector<int> kept;
  kept.reserve(keypoints.size());
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const cv::KeyPoint& keypoint = keypoints[i];
    if (!std::isfinite(keypoint.pt.x) || !std::isfinite(keypoint.pt.y)) continue;
    const cv::Point pixel = KeypointPixel(keypoint);
    if (!bounds.contains(pixel)) continue;
    if (!mask.empty() && mask.at<uchar>(pixel) == 0) continue;
    kept.push_back(i);
  }
  // Keypoints that compare equal (rare: the same point twice) are ordered by their descriptors, so
  // that the output never depends on the order the plugin produced them in.
  const std::size_t row_bytes = descriptors.empty() ? 0 : descriptors.cols * descriptors.elemSize();
  auto stronger = [&](int a, int b) {
    if (StrongerKeypoint(keypoints[a], keypoints[b])) return true;
    if (StrongerKeypoint(keypoints[b], keypoints[a])) return false;
    return row_bytes > 0 && std::memcmp(descriptors.ptr(a), descriptors.ptr(b), row_bytes) < 0;
  };
  if (max_features > 0 && kept.size() > static_cast<std::size_t>(max_features)) {
    std::partial_sort(kept.begin(), kept.begin() + max_features, kept.end(), stronger);
    kept.resize(max_features);
  } else {
    std::sort(kept.begin(), kept.end(), stronger);
  }

  Features features;
  features.norm = norm;
  features.extent = cv::Rect2d(-0.5, -0.5, image_size.width, image_size.height);
  features.keypoints.reserve(kept.size());
  features.descriptors.create(static_cast<int>(kept.size()), descriptors.cols, type);
  for (int row = 0; row < static_cast<int>(kept.size()); ++row) {
    features.keypoints.push_back(keypoints[kept[row]]);
    descriptors.row(kept[row]).copyTo(features.descriptors.row(row));
  }
  return features;
}

}  // namespace glvl
