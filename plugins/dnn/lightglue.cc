#include "plugins/dnn/lightglue.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <opencv2/dnn.hpp>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"
#include "plugins/dnn/dnn_model.h"
#include "plugins/dnn/dnn_postprocess.h"

namespace glvl {

namespace fs = std::filesystem;

bool LightGlueOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(!model.empty(), "LightGlueOptions.model", "''", "a bundled model or a sidecar file");
  GLVL_REQUIRE(max_keypoints > 0, "LightGlueOptions.max_keypoints", max_keypoints, "> 0");
  GLVL_REQUIRE(min_confidence < 1 && std::isfinite(min_confidence),
               "LightGlueOptions.min_confidence", min_confidence, "< 1 (negative: the model's)");
  return true;
}

void Bind(Config& block, LightGlueOptions* o) {
  block.Read("model", &o->model);
  block.Read("max_keypoints", &o->max_keypoints);
  block.Read("min_confidence", &o->min_confidence);
  block.Accept("name");  // the plugin's name, read by the registry
}

LightGlueOptions LightGlueOptions::FromConfig(Config& block) {
  return ReadOptions<LightGlueOptions>(block);
}

Config LightGlueOptions::ToConfig() const { return WriteOptions(*this); }

bool LightGlueModelSpec::IsValid(std::string* error) const {
  const std::string where = path.empty() ? "LightGlueModelSpec" : path;
  GLVL_REQUIRE(!model.empty(), where << ": model", "''", "the model's name");
  GLVL_REQUIRE(descriptor_dim >= 1, where << ": descriptor_dim", descriptor_dim, "> 0");
  GLVL_REQUIRE(min_confidence >= 0 && min_confidence < 1, where << ": min_confidence",
               min_confidence, "in [0, 1)");
  return true;
}

LightGlueModelSpec LightGlueModelSpec::Load(const std::string& path) {
  Config file = Config::Load(path);
  LightGlueModelSpec spec;
  spec.path = path;
  std::string kind = "features";  // the feature models' sidecars have no kind
  file.Read("kind", &kind);
  GLVL_CHECK_ARG(kind == "matcher", file.Where("kind")
                                        << " = '" << kind << "': not a matcher model (kind: "
                                        << "matcher); the bundled one is xfeat_lighterglue");
  spec.model = file.Require<std::string>("model");
  const std::string onnx = file.Require<std::string>("onnx");
  spec.descriptor_dim = file.Require<int>("descriptor_dim");
  file.Read("min_confidence", &spec.min_confidence);
  file.CheckNoUnknownKeys();
  GLVL_CHECK_ARG(!onnx.empty(), file.Where("onnx") << " is empty, must name the ONNX file");
  const fs::path onnx_path(onnx);
  spec.onnx = onnx_path.is_absolute() ? onnx : (fs::path(path).parent_path() / onnx_path).string();
  ThrowIfInvalid(spec);
  return spec;
}

struct LightGlueModel::Impl {
  LightGlueModelSpec spec;
  mutable std::mutex mutex;
  mutable cv::dnn::Net net;
};

namespace {

const std::vector<std::string> kOutputs = {"sim", "z0", "z1"};

}  // namespace

LightGlueModel::LightGlueModel(const std::string& sidecar_path)
    : impl_(std::make_unique<Impl>()) {
  Impl& impl = *impl_;
  impl.spec = LightGlueModelSpec::Load(sidecar_path);
  const LightGlueModelSpec& s = impl.spec;
  GLVL_CHECK_IO(fs::is_regular_file(s.onnx), s.path << ": onnx = " << s.onnx << ": no such file");
  try {
    impl.net = cv::dnn::readNetFromONNX(s.onnx);
  } catch (const cv::Exception& e) {
    GLVL_THROW_IO(s.onnx << ": OpenCV DNN cannot load the graph: " << e.what());
  }
  GLVL_CHECK_IO(!impl.net.empty(), s.onnx << ": OpenCV DNN loaded an empty graph");
  impl.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const std::vector<std::string> names = impl.net.getLayerNames();
  for (const std::string& output : kOutputs) {
    GLVL_CHECK_ARG(std::find(names.begin(), names.end(), output) != names.end(),
                   s.path << ": '" << output << "' is not an output of " << s.onnx
                          << "; its outputs: " << Join(impl.net.getUnconnectedOutLayersNames()));
  }
}

LightGlueModel::~LightGlueModel() = default;

const LightGlueModelSpec& LightGlueModel::spec() const { return impl_->spec; }

LightGlueOutputs LightGlueModel::Run(const cv::Mat& kpts0, const cv::Mat& kpts1,
                                     const cv::Mat& desc0, const cv::Mat& desc1) const {
  const LightGlueModelSpec& s = impl_->spec;
  const auto check = [&](const cv::Mat& kpts, const cv::Mat& desc, int image) {
    GLVL_CHECK_ARG(kpts.type() == CV_32F && kpts.cols == 2 && kpts.rows >= 1 &&
                       desc.type() == CV_32F && desc.cols == s.descriptor_dim &&
                       desc.rows == kpts.rows,
                   s.model << ": image " << image << ": expected N x 2 keypoints and N x "
                           << s.descriptor_dim << " descriptors (CV_32F, N >= 1); got "
                           << kpts.rows << " x " << kpts.cols << " and " << desc.rows << " x "
                           << desc.cols);
  };
  check(kpts0, desc0, 0);
  check(kpts1, desc1, 1);
  std::vector<cv::Mat> outputs;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    try {
      cv::dnn::Net& net = impl_->net;
      net.setInput(kpts0.isContinuous() ? kpts0 : kpts0.clone(), "kpts0");
      net.setInput(kpts1.isContinuous() ? kpts1 : kpts1.clone(), "kpts1");
      net.setInput(desc0.isContinuous() ? desc0 : desc0.clone(), "desc0");
      net.setInput(desc1.isContinuous() ? desc1 : desc1.clone(), "desc1");
      net.forward(outputs, kOutputs);
    } catch (const cv::Exception& e) {
      GLVL_THROW_IO(s.onnx << ": OpenCV DNN failed on " << kpts0.rows << " and " << kpts1.rows
                           << " keypoints: " << e.what());
    }
  }
  // The outputs are views of the network's buffers, which the next pass overwrites.
  LightGlueOutputs out;
  out.sim = outputs[0].reshape(1, kpts0.rows).clone();
  out.z0 = outputs[1].reshape(1, kpts0.rows).clone();
  out.z1 = outputs[2].reshape(1, kpts1.rows).clone();
  GLVL_CHECK(out.sim.cols == kpts1.rows && out.z0.cols == 1 && out.z1.cols == 1);
  return out;
}

cv::Mat NormalizedKeypoints(const Features& features, int count) {
  GLVL_CHECK_ARG(count >= 0 && static_cast<std::size_t>(count) <= features.size(),
                 "NormalizedKeypoints: " << count << " of " << features.size() << " keypoints");
  cv::Rect2d extent = features.extent;
  if (extent.width <= 0 || extent.height <= 0) {
    // Unknown: the keypoints' bounding box (at least one pixel across).
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    for (int i = 0; i < count; ++i) {
      const cv::Point2f& p = features.keypoints[i].pt;
      x0 = i == 0 ? p.x : std::min(x0, p.x), x1 = i == 0 ? p.x : std::max(x1, p.x);
      y0 = i == 0 ? p.y : std::min(y0, p.y), y1 = i == 0 ? p.y : std::max(y1, p.y);
    }
    extent = cv::Rect2d(x0 - 0.5, y0 - 0.5, x1 - x0 + 1, y1 - y0 + 1);
  }
  const double cx = extent.x + extent.width / 2, cy = extent.y + extent.height / 2;
  const double half = std::max(extent.width, extent.height) / 2;
  cv::Mat normalized(count, 2, CV_32F);
  for (int i = 0; i < count; ++i) {
    const cv::Point2f& p = features.keypoints[i].pt;
    normalized.at<float>(i, 0) = static_cast<float>((p.x - cx) / half);
    normalized.at<float>(i, 1) = static_cast<float>((p.y - cy) / half);
  }
  return normalized;
}

namespace {

class LightGlueMatcher : public Matcher {
 public:
  LightGlueMatcher(const LightGlueOptions& options, const std::string& sidecar)
      : options_(options), model_(std::make_unique<LightGlueModel>(sidecar)) {
    const LightGlueModelSpec& spec = model_->spec();
    min_confidence_ = options.min_confidence >= 0 ? options.min_confidence : spec.min_confidence;
  }

  std::vector<cv::DMatch> Match(const Features& query, const Features& train) const override {
    const LightGlueModelSpec& spec = model_->spec();
    const auto check = [&](const Features& f, const char* side) {
      GLVL_CHECK_ARG(f.norm == DescriptorNorm::kL2 && f.descriptors.type() == CV_32F &&
                         f.descriptors.rows == static_cast<int>(f.size()) &&
                         (f.empty() || f.descriptors.cols == spec.descriptor_dim),
                     "lightglue matcher (model " << spec.model << "): the " << side
                         << " features must have one " << spec.descriptor_dim
                         << "-dimensional float (L2) descriptor per keypoint, from the detector "
                            "the model was trained for (XFeat: detector {name: dnn, model: "
                            "xfeat}); got "
                         << f.descriptors.rows << " x " << f.descriptors.cols << " "
                         << DescriptorNormName(f.norm) << " descriptors for " << f.size()
                         << " keypoints");
    };
    check(query, "query");
    check(train, "train");
    if (query.empty() || train.empty()) return {};
    const int n0 = std::min(static_cast<int>(query.size()), options_.max_keypoints);
    const int n1 = std::min(static_cast<int>(train.size()), options_.max_keypoints);
    const LightGlueOutputs outputs =
        model_->Run(NormalizedKeypoints(query, n0), NormalizedKeypoints(train, n1),
                    query.descriptors.rowRange(0, n0), train.descriptors.rowRange(0, n1));
    return LightGlueAssign(outputs.sim, outputs.z0, outputs.z1, min_confidence_);
  }

  std::string Name() const override { return "lightglue"; }

 private:
  LightGlueOptions options_;
  std::unique_ptr<LightGlueModel> model_;
  double min_confidence_ = 0.1;
};

}  // namespace

void RegisterLightGlueMatcher(Registry<Matcher>* registry) {
  registry->Register(
      "lightglue",
      "learned matching by attention over both images' keypoints (LightGlue; LighterGlue for "
      "XFeat) via OpenCV DNN",
      [](Config& block) -> std::unique_ptr<Matcher> {
        const LightGlueOptions options = LightGlueOptions::FromConfig(block);
        return std::make_unique<LightGlueMatcher>(
            options, ResolveDnnModel(options.model, block.Where("model")));
      });
}

}  // namespace glvl
