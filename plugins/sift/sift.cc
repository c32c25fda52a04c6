#include "plugins/sift/sift.h"

#include <cmath>
#include <memory>
#include <opencv2/features2d.hpp>

#include "libglvl/util/check.h"

namespace glvl {

bool SiftOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(max_features > 0, "SiftOptions.max_features", max_features, "> 0");
  GLVL_REQUIRE(octave_layers >= 1, "SiftOptions.octave_layers", octave_layers, ">= 1");
  GLVL_REQUIRE(contrast_threshold >= 0 && std::isfinite(contrast_threshold),
               "SiftOptions.contrast_threshold", contrast_threshold, ">= 0");
  GLVL_REQUIRE(edge_threshold > 0 && std::isfinite(edge_threshold), "SiftOptions.edge_threshold",
               edge_threshold, "> 0");
  GLVL_REQUIRE(sigma > 0 && std::isfinite(sigma), "SiftOptions.sigma", sigma, "> 0");
  return true;
}

void Bind(Config& block, SiftOptions* o) {
  block.Read("max_features", &o->max_features);
  block.Read("octave_layers", &o->octave_layers);
  block.Read("contrast_threshold", &o->contrast_threshold);
  block.Read("edge_threshold", &o->edge_threshold);
  block.Read("sigma", &o->sigma);
  block.Read("root_sift", &o->root_sift);
  block.Accept("name");  // the plugin's name, read by the registry
}

SiftOptions SiftOptions::FromConfig(Config& block) { return ReadOptions<SiftOptions>(block); }

Config SiftOptions::ToConfig() const { return WriteOptions(*this); }

namespace {

// RootSIFT: each row L1-normalised, then its square root taken (SIFT values are non-negative).
void ToRootSift(cv::Mat* descriptors) {
  for (int row = 0; row < descriptors->rows; ++row) {
    float* values = descriptors->ptr<float>(row);
    double sum = 0;
    for (int col = 0; col < descriptors->cols; ++col) sum += std::abs(values[col]);
    if (sum <= 0) continue;
    const float scale = static_cast<float>(1.0 / sum);
    for (int col = 0; col < descriptors->cols; ++col) {
      values[col] = std::sqrt(std::abs(values[col]) * scale);
    }
  }
}

class SiftDetector : public Detector {
 public:
  explicit SiftDetector(const SiftOptions& options) : options_(options) {
    ThrowIfInvalid(options_);
  }

  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    CheckDetectorInput(image, mask);
    // cv::SIFT applies the mask after keeping its nfeatures strongest, so with a mask it would
    // return fewer features than it could: then it keeps all and FinishDetection() selects.
    // A cv::SIFT per call keeps Detect() const and thread-safe; creating one only stores options.
    const int keep = mask.empty() ? options_.max_features : 0;
    cv::Ptr<cv::SIFT> sift =
        cv::SIFT::create(keep, options_.octave_layers, options_.contrast_threshold,
                         options_.edge_threshold, options_.sigma);
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    sift->detectAndCompute(image, mask, keypoints, descriptors);
    if (descriptors.empty()) descriptors.create(0, sift->descriptorSize(), CV_32F);
    // OpenCV 4.6 builds its first octave by doubling the image with pixel centres aligned
    // (upsampled pixel u is image pixel u / 2 - 0.25), then halves the keypoint coordinates:
    // every keypoint is 0.25 px right of and below its true position, in the image's own axes.
    for (cv::KeyPoint& keypoint : keypoints) keypoint.pt -= cv::Point2f(0.25f, 0.25f);
    Features features = FinishDetection(keypoints, descriptors, DescriptorNorm::kL2, image.size(),
                                        mask, options_.max_features);
    if (options_.root_sift) ToRootSift(&features.descriptors);
    return features;
  }

  DescriptorNorm Norm() const override { return DescriptorNorm::kL2; }
  std::string Name() const override { return "sift"; }
  // SIFT leaves 5 pixels of each octave's image free at its border: 32 px of margin keeps octaves
  // 0 to 2 (keypoints up to about 30 px, most of them) off it.
  int ContextPx() const override { return 32; }

 private:
  SiftOptions options_;
};

}  // namespace

void RegisterSiftPlugin(Registry<Detector>* registry) {
  registry->Register("sift",
                     "SIFT keypoints and descriptors (OpenCV), RootSIFT by default, L2 norm",
                     [](Config& block) -> std::unique_ptr<Detector> {
                       return std::make_unique<SiftDetector>(SiftOptions::FromConfig(block));
                     });
}

}  // namespace glvl
