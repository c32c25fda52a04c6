#include "plugins/orb/orb.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/features2d.hpp>
#include <vector>

#include "libglvl/util/check.h"

namespace glvl {

bool OrbOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(max_features > 0, "OrbOptions.max_features", max_features, "> 0");
  GLVL_REQUIRE(scale_factor > 1 && std::isfinite(scale_factor), "OrbOptions.scale_factor",
               scale_factor, "> 1");
  GLVL_REQUIRE(levels >= 1, "OrbOptions.levels", levels, ">= 1");
  GLVL_REQUIRE(fast_threshold >= 0 && fast_threshold <= 255, "OrbOptions.fast_threshold",
               fast_threshold, "in [0, 255]");
  GLVL_REQUIRE(edge_threshold >= 0, "OrbOptions.edge_threshold", edge_threshold, ">= 0");
  GLVL_REQUIRE(patch_size >= 2, "OrbOptions.patch_size", patch_size, ">= 2");
  return true;
}

void Bind(Config& block, OrbOptions* o) {
  block.Read("max_features", &o->max_features);
  block.Read("scale_factor", &o->scale_factor);
  block.Read("levels", &o->levels);
  block.Read("fast_threshold", &o->fast_threshold);
  block.Read("edge_threshold", &o->edge_threshold);
  block.Read("patch_size", &o->patch_size);
  block.Accept("name");  // the plugin's name, read by the registry
}

OrbOptions OrbOptions::FromConfig(Config& block) { return ReadOptions<OrbOptions>(block); }

Config OrbOptions::ToConfig() const { return WriteOptions(*this); }

namespace {

// cv::ORB asserts when a pyramid level rounds to zero pixels (images a few pixels wide): this is
// how many of the first `levels` levels are at least 2 pixels wide, with ORB's own rounding. It
// changes nothing for images large enough to hold a keypoint.
int UsableLevels(cv::Size size, float scale_factor, int levels) {
  const float smaller_side = static_cast<float>(std::min(size.width, size.height));
  while (levels > 1 &&
         cvRound(smaller_side / std::pow(scale_factor, static_cast<float>(levels - 1))) < 2) {
    --levels;
  }
  return levels;
}

// cv::ORB reports a keypoint found at (x, y) of pyramid level k as (x, y) * s^k. Each level is
// resized from the one before with pixel centres aligned (INTER_LINEAR_EXACT) to
// cvRound(side / s^k) pixels, so that pixel's centre lies at (x + 0.5) * side / side_k - 0.5 in the
// image: without this the coarser levels' keypoints are 0.1-0.7 px off, in each image's own axes.
void CorrectPyramidPositions(cv::Size size, float scale_factor,
                             std::vector<cv::KeyPoint>* keypoints) {
  for (cv::KeyPoint& keypoint : *keypoints) {
    if (keypoint.octave <= 0) continue;
    // As cv::ORB computes its level scale and size.
    const float scale = static_cast<float>(
        std::pow(static_cast<double>(scale_factor), static_cast<double>(keypoint.octave)));
    const int width = cvRound(size.width / scale);
    const int height = cvRound(size.height / scale);
    keypoint.pt.x = (keypoint.pt.x / scale + 0.5f) * size.width / width - 0.5f;
    keypoint.pt.y = (keypoint.pt.y / scale + 0.5f) * size.height / height - 0.5f;
  }
}

class OrbDetector : public Detector {
 public:
  explicit OrbDetector(const OrbOptions& options) : options_(options) { ThrowIfInvalid(options_); }

  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    CheckDetectorInput(image, mask);
    const float scale_factor = static_cast<float>(options_.scale_factor);
    const int levels = UsableLevels(image.size(), scale_factor, options_.levels);
    // cv::ORB tests its coarser levels against a resized mask thresholded at 255, so a mask of 1s
    // would keep nothing there: pass the mask as 0 and 255.
    cv::Mat binary_mask;
    if (!mask.empty()) cv::compare(mask, 0, binary_mask, cv::CMP_NE);
    // A cv::ORB per call keeps Detect() const and thread-safe; creating one only stores options.
    cv::Ptr<cv::ORB> orb = cv::ORB::create(
        options_.max_features, scale_factor, levels, options_.edge_threshold, /*firstLevel=*/0,
        /*WTA_K=*/2, cv::ORB::HARRIS_SCORE, options_.patch_size, options_.fast_threshold);
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    orb->detectAndCompute(image, binary_mask, keypoints, descriptors);
    if (descriptors.empty()) descriptors.create(0, orb->descriptorSize(), CV_8U);
    CorrectPyramidPositions(image.size(), scale_factor, &keypoints);
    // ORB tests a resized mask at its coarser levels, so a keypoint there can land on a masked
    // pixel at full resolution; FinishDetection() drops it, and any extra kept on tied scores.
    return FinishDetection(keypoints, descriptors, DescriptorNorm::kHamming, image.size(), mask,
                           options_.max_features);
  }

  DescriptorNorm Norm() const override { return DescriptorNorm::kHamming; }
  std::string Name() const override { return "orb"; }
  // No ContextPx(): ORB's features are local, but its max_features strongest are kept per image,
  // and fill cells unevenly: gathered from grid cells, a turku patch held 1100 to 4000 features
  // against 2000 detected on its own, and turku-native:orb-exhaustive fell from 94 to 69% of
  // frames within 5 m. The index detects ORB per patch.

 private:
  OrbOptions options_;
};

}  // namespace

void RegisterOrbPlugin(Registry<Detector>* registry) {
  registry->Register("orb", "ORB keypoints and 256-bit binary descriptors (OpenCV), Hamming norm",
                     [](Config& block) -> std::unique_ptr<Detector> {
                       return std::make_unique<OrbDetector>(OrbOptions::FromConfig(block));
                     });
}

}  // namespace glvl
