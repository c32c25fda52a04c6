#include "plugins/dnn/dnn.h"

#include <cmath>
#include <memory>

#include "libglvl/util/check.h"
#include "plugins/dnn/dnn_model.h"
#include "plugins/dnn/dnn_postprocess.h"
#include "plugins/dnn/lightglue.h"

namespace glvl {

bool DnnDetectorOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(!model.empty(), "DnnDetectorOptions.model", "''",
               "a bundled model or a sidecar file");
  GLVL_REQUIRE(max_features > 0, "DnnDetectorOptions.max_features", max_features, "> 0");
  GLVL_REQUIRE(detection_threshold < 1 && std::isfinite(detection_threshold),
               "DnnDetectorOptions.detection_threshold", detection_threshold,
               "< 1 (negative: the model's)");
  return true;
}

void Bind(Config& block, DnnDetectorOptions* o) {
  block.Read("model", &o->model);
  block.Read("max_features", &o->max_features);
  block.Read("detection_threshold", &o->detection_threshold);
  block.Read("nms_radius", &o->nms_radius);
  block.Accept("name");  // the plugin's name, read by the registry
}

DnnDetectorOptions DnnDetectorOptions::FromConfig(Config& block) {
  return ReadOptions<DnnDetectorOptions>(block);
}

Config DnnDetectorOptions::ToConfig() const { return WriteOptions(*this); }

bool DnnRetrieverOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(!model.empty(), "DnnRetrieverOptions.model", "''",
               "a bundled model or a sidecar file");
  GLVL_REQUIRE(gem_p >= 0 && std::isfinite(gem_p), "DnnRetrieverOptions.gem_p", gem_p,
               "> 0 (0: the model's)");
  return true;
}

void Bind(Config& block, DnnRetrieverOptions* o) {
  block.Read("model", &o->model);
  block.Read("gem_p", &o->gem_p);
  block.Accept("name");  // the plugin's name, read by the registry
}

DnnRetrieverOptions DnnRetrieverOptions::FromConfig(Config& block) {
  return ReadOptions<DnnRetrieverOptions>(block);
}

Config DnnRetrieverOptions::ToConfig() const { return WriteOptions(*this); }

namespace {

bool IsBlank(const cv::Mat& image) {
  double low = 0, high = 0;
  cv::minMaxLoc(image, &low, &high);
  return low == high;
}

class DnnDetector : public Detector {
 public:
  DnnDetector(const DnnDetectorOptions& options, std::shared_ptr<const DnnModel> model)
      : model_(std::move(model)) {
    ThrowIfInvalid(options);
    const DnnModelSpec& spec = model_->spec();
    detection_.max_features = options.max_features;
    detection_.threshold =
        options.detection_threshold >= 0 ? options.detection_threshold : spec.detection_threshold;
    detection_.nms_radius = options.nms_radius >= 0 ? options.nms_radius : spec.nms_radius;
  }

  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    CheckDetectorInput(image, mask);
    // A constant image has no structure to detect; a network still answers with a periodic
    // response (its cells all see the same input), which is no keypoint.
    if (IsBlank(image)) {
      Features none;
      none.descriptors.create(0, model_->spec().descriptor_dim, CV_32F);
      return none;
    }
    return DetectDnnFeatures(model_->Run(image), model_->spec(), detection_, mask);
  }

  DescriptorNorm Norm() const override { return DescriptorNorm::kL2; }
  std::string Name() const override { return "dnn"; }
  // Convolutional features are learned upright: the Localizer turns frames north up.
  bool RotationInvariant() const override { return false; }
  std::string Fingerprint() const override { return model_->fingerprint(); }

 private:
  std::shared_ptr<const DnnModel> model_;
  DnnDetection detection_;
};

class DnnRetriever : public GlobalDescriptor {
 public:
  DnnRetriever(const DnnRetrieverOptions& options, std::shared_ptr<const DnnModel> model)
      : model_(std::move(model)) {
    ThrowIfInvalid(options);
    gem_p_ = options.gem_p > 0 ? options.gem_p : model_->spec().gem_p;
  }

  std::string Name() const override { return "dnn"; }
  bool RotationInvariant() const override { return false; }
  std::string Fingerprint() const override { return model_->fingerprint(); }

  cv::Mat Describe(const cv::Mat& image, const Features&) const override {
    GLVL_CHECK_ARG(!image.empty() && image.type() == CV_8UC1,
                   "dnn retriever: expected a non-empty 8-bit gray image");
    const DnnOutputs outputs = model_->Run(image);
    return GemDescriptor(outputs.global.empty() ? outputs.desc : outputs.global, gem_p_);
  }

 private:
  std::shared_ptr<const DnnModel> model_;
  double gem_p_ = 3;
};

}  // namespace

void RegisterDnnPlugin(Registry<Detector>* detectors, Registry<GlobalDescriptor>* retrievers,
                       Registry<Matcher>* matchers) {
  if (matchers != nullptr) RegisterLightGlueMatcher(matchers);
  if (detectors != nullptr) {
    detectors->Register(
        "dnn", "learned keypoints and descriptors (XFeat, GLVL encoder) via OpenCV DNN, L2 norm",
        [](Config& block) -> std::unique_ptr<Detector> {
          const DnnDetectorOptions options = DnnDetectorOptions::FromConfig(block);
          return std::make_unique<DnnDetector>(
              options, DnnModel::Get(ResolveDnnModel(options.model, block.Where("model"))));
        });
  }
  if (retrievers != nullptr) {
    retrievers->Register(
        "dnn", "learned global descriptor (GeM of a network's feature map) via OpenCV DNN",
        [](Config& block) -> std::unique_ptr<GlobalDescriptor> {
          const DnnRetrieverOptions options = DnnRetrieverOptions::FromConfig(block);
          return std::make_unique<DnnRetriever>(
              options, DnnModel::Get(ResolveDnnModel(options.model, block.Where("model"))));
        });
  }
}

}  // namespace glvl
