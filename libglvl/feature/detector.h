// Detector: finds keypoints in an image and computes one descriptor per keypoint.
//
// Implementations are plugins (plugins/sift, plugins/orb, ...) that register a factory by name in
// DetectorRegistry(); a config block such as { name: sift, max_features: 2000 } then picks one:
//
//   RegisterSiftPlugin(&DetectorRegistry());
//   std::unique_ptr<Detector> detector = DetectorRegistry().Create(block);
//   Features features = detector->Detect(gray);
//
// Every plugin meets the same contract, checked by CheckDetectorConformance()
// (libglvl/testing/detector_conformance.h). A plugin gets most of it by calling
// CheckDetectorInput() first and FinishDetection() last.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/util/registry.h"

namespace glvl {

class Detector {
 public:
  virtual ~Detector() = default;

  // Detects keypoints in `image` and computes one descriptor row per keypoint.
  //  - image: 8-bit gray (CV_8UC1), not empty.
  //  - mask: empty, or CV_8UC1 of the image's size; keypoints are kept only where it is nonzero
  //    (in the pixel KeypointPixel() names).
  // Returns keypoints inside the image, in a deterministic order (the same input gives the same
  // output), with descriptors of the type Norm() implies and features.norm == Norm(). A blank
  // (constant) image gives no features. Throws std::invalid_argument on an invalid image or mask.
  // The sift and orb plugins may be called from several threads at once; a plugin that may not
  // says so in its header.
  virtual Features Detect(const cv::Mat& image, const cv::Mat& mask = {}) const = 0;

  // How the descriptors compare; the matcher picks L2 or Hamming from this.
  virtual DescriptorNorm Norm() const = 0;

  // The registered name ("sift").
  virtual std::string Name() const = 0;
  // True when the features of an image turned by any angle match those of the image (SIFT and
  // ORB assign each keypoint an orientation). The Localizer turns the frame towards the map
  // (north up) before detecting with a detector that is not, and otherwise searches rotations
  // (LocalizerOptions::rotation_step_deg).
  virtual bool RotationInvariant() const { return true; }
  // How far the pixels that a feature depends on reach from it, in image pixels, when that is
  // local: an image's features are then those of its pieces read with this much margin (SIFT: 32,
  // its octaves 0 to 2), and a patch index detects
  // the map once per cell of a grid and gathers each patch's features from its cells
  // (FeatureCells), several cells at once: such a detector's Detect() must be thread-safe. 0 (the
  // default) for a detector that normalises its image as a whole (XFeat's instance
  // normalisation) or whose strongest features are chosen per image (ORB: its cells fill
  // unevenly): the index then detects each patch on its own, one at a time.
  virtual int ContextPx() const { return 0; }
  // What the features depend on beyond the config block, for the index cache: "" for SIFT and
  // ORB; the dnn plugin's model files' hash (a retrained model must not reuse an index).
  virtual std::string Fingerprint() const { return ""; }
};

// The registry of detector plugins (kind "detector"). Empty until plugins register themselves.
Registry<Detector>& DetectorRegistry();

// The input check every Detect() starts with. Throws std::invalid_argument when `image` is empty
// or not CV_8UC1 ("expected an 8-bit single-channel image (CV_8UC1), got CV_8UC3 640x480"), or
// when `mask` is neither empty nor CV_8UC1 of the image's size.
void CheckDetectorInput(const cv::Mat& image, const cv::Mat& mask);

// The pixel that keypoint `keypoint` lies in: (cvRound(x), cvRound(y)), from OpenCV's convention
// that (0, 0) is the centre of the top-left pixel. Used for the mask and the image bounds.
cv::Point KeypointPixel(const cv::KeyPoint& keypoint);

// The order in which detectors return keypoints: strongest (highest response) first; ties are
// broken by position (y, then x), size, angle and octave, so that the order is total and does not
// depend on how a detector's threads happened to interleave.
bool StrongerKeypoint(const cv::KeyPoint& a, const cv::KeyPoint& b);

// The common last step of Detect(): from a plugin's raw output (`descriptors` with one row per
// keypoint, of type DescriptorType(norm)), drops keypoints whose pixel is outside `image_size` or
// where `mask` (empty: keep all) is 0, keeps the `max_features` strongest (0 keeps all), sorts them
// with StrongerKeypoint() and reorders the descriptor rows to match. The result always has
// descriptors of the right type, with zero rows when nothing is kept, and the extent of an image
// of `image_size`.
Features FinishDetection(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                         DescriptorNorm norm, cv::Size image_size, const cv::Mat& mask,
                         int max_features);

}  // namespace glvl
