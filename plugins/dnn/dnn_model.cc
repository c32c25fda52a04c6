#include "plugins/dnn/dnn_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <map>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/strings.h"

namespace glvl {

namespace fs = std::filesystem;

bool DnnModelSpec::IsValid(std::string* error) const {
  const std::string where = path.empty() ? "DnnModelSpec" : path;
  GLVL_REQUIRE(!model.empty(), where << ": model", "''", "the model's name");
  GLVL_REQUIRE(input_scale > 0 && std::isfinite(input_scale), where << ": input_scale",
               input_scale, "> 0");
  GLVL_REQUIRE(input_multiple >= 1, where << ": input_multiple", input_multiple, ">= 1");
  GLVL_REQUIRE(cell >= 1, where << ": cell", cell, ">= 1");
  GLVL_REQUIRE(input_multiple % cell == 0, where << ": input_multiple", input_multiple,
               "a multiple of cell (" << cell << ")");
  GLVL_REQUIRE(!semi.empty() && !desc.empty(), where << ": semi, desc",
               "'" << semi << "', '" << desc << "'", "the names of outputs of the graph");
  GLVL_REQUIRE(gem_p > 0 && std::isfinite(gem_p), where << ": gem_p", gem_p, "> 0");
  GLVL_REQUIRE(descriptor_dim >= 1, where << ": descriptor_dim", descriptor_dim, "> 0");
  GLVL_REQUIRE(global_dim >= 0 && global.empty() == (global_dim == 0), where << ": global_dim",
               global_dim, "> 0 with a global output and 0 without");
  GLVL_REQUIRE(detection_threshold >= 0 && detection_threshold < 1,
               where << ": detection_threshold", detection_threshold, "in [0, 1)");
  GLVL_REQUIRE(nms_radius >= 0, where << ": nms_radius", nms_radius, ">= 0");
  return true;
}

DnnModelSpec DnnModelSpec::Load(const std::string& path) {
  Config file = Config::Load(path);
  DnnModelSpec spec;
  spec.path = path;
  std::string kind = "features";
  file.Read("kind", &kind);
  GLVL_CHECK_ARG(kind == "features", file.Where("kind")
                                         << " = '" << kind << "': not a feature model (kind: "
                                         << "features); a matcher model is used as matcher {name: "
                                         << "lightglue, model: ...}");
  spec.model = file.Require<std::string>("model");
  const std::string onnx = file.Require<std::string>("onnx");
  file.Read("input_scale", &spec.input_scale);
  file.Read("input_multiple", &spec.input_multiple);
  file.Read("cell", &spec.cell);
  file.Read("semi", &spec.semi);
  file.Read("desc", &spec.desc);
  file.Read("heatmap", &spec.heatmap);
  file.Read("global", &spec.global);
  file.Read("gem_p", &spec.gem_p);
  spec.descriptor_dim = file.Require<int>("descriptor_dim");
  file.Read("global_dim", &spec.global_dim);
  file.Read("detection_threshold", &spec.detection_threshold);
  file.Read("nms_radius", &spec.nms_radius);
  std::string sampling = "bilinear";
  file.Read("descriptor_sampling", &sampling);
  file.Read("normalize_dense", &spec.normalize_dense);
  file.CheckNoUnknownKeys();
  if (sampling == "bilinear") {
    spec.descriptor_sampling = DnnSampling::kBilinear;
  } else if (sampling == "bicubic") {
    spec.descriptor_sampling = DnnSampling::kBicubic;
  } else {
    GLVL_THROW_ARG(file.Where("descriptor_sampling")
                   << " = '" << sampling << "', expected bilinear or bicubic");
  }
  GLVL_CHECK_ARG(!onnx.empty(), file.Where("onnx") << " is empty, must name the ONNX file");
  const fs::path onnx_path(onnx);
  spec.onnx = onnx_path.is_absolute() ? onnx : (fs::path(path).parent_path() / onnx_path).string();
  ThrowIfInvalid(spec);
  return spec;
}

std::string DnnModelDir() {
  if (const char* env = std::getenv("GLVL_MODEL_DIR"); env != nullptr && *env != '\0') return env;
#ifdef GLVL_DNN_SOURCE_MODEL_DIR
  if (fs::is_directory(GLVL_DNN_SOURCE_MODEL_DIR)) return GLVL_DNN_SOURCE_MODEL_DIR;
#endif
#ifdef GLVL_DNN_INSTALL_MODEL_DIR
  return GLVL_DNN_INSTALL_MODEL_DIR;
#else
  return "models";
#endif
}

std::vector<std::string> BundledDnnModels() { return {"glvl_joint", "glvl_separate", "xfeat"}; }

namespace {

bool IsModelName(const std::string& model) {
  return !model.empty() && model.find('/') == std::string::npos &&
         !EndsWithNoCase(model, ".yaml") && !EndsWithNoCase(model, ".yml");
}

// The sidecar files in `dir`, by model name, for messages.
std::vector<std::string> ModelsIn(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

std::string ResolveDnnModel(const std::string& model, const std::string& where) {
  GLVL_CHECK_ARG(!model.empty(), where << " is empty; give a bundled model ("
                                       << Join(BundledDnnModels())
                                       << ") or the path of a sidecar .yaml file");
  if (!IsModelName(model)) {
    GLVL_CHECK_ARG(fs::is_regular_file(model),
                   where << " = '" << model << "': no such sidecar file");
    return model;
  }
  const std::string dir = DnnModelDir();
  const std::string path = (fs::path(dir) / (model + ".yaml")).string();
  if (fs::is_regular_file(path)) return path;
  const std::vector<std::string> available = ModelsIn(dir);
  const std::vector<std::string> bundled = BundledDnnModels();
  const bool is_bundled = std::find(bundled.begin(), bundled.end(), model) != bundled.end();
  GLVL_THROW_ARG(where << " = '" << model << "': no model file " << path << " (models in " << dir
                       << ": " << (available.empty() ? "none" : Join(available)) << ")"
                       << (is_bundled && model != "xfeat"
                               ? "; the GLVL models are made by `make train`"
                               : "; give a bundled model or the path of a sidecar .yaml file"));
}

struct DnnModel::Impl {
  DnnModelSpec spec;
  mutable std::mutex mutex;
  mutable cv::dnn::Net net;
  std::vector<std::string> output_names;  // the outputs the sidecar names, in DnnOutputs order
  std::string fingerprint;                // hash of the sidecar and graph bytes
  // The last image and its outputs.
  mutable std::uint64_t last_hash = 0;
  mutable cv::Mat last_image;
  mutable DnnOutputs last_outputs;
  mutable long long forward_passes = 0;

  DnnOutputs Forward(const cv::Mat& image) const;
};

namespace {

// The four outputs a sidecar can name: its key, the graph's output name (empty: none) and where
// DnnOutputs keeps it, in the order the graph is asked for them.
struct OutputSlot {
  const char* key;
  const std::string* name;
  cv::Mat DnnOutputs::*map;
};
std::array<OutputSlot, 4> OutputSlots(const DnnModelSpec& s) {
  return {{{"semi", &s.semi, &DnnOutputs::semi},
           {"desc", &s.desc, &DnnOutputs::desc},
           {"heatmap", &s.heatmap, &DnnOutputs::heatmap},
           {"global", &s.global, &DnnOutputs::global}}};
}

// FNV-1a.
struct Fnv1a {
  std::uint64_t hash = 1469598103934665603ull;
  void operator()(const unsigned char* bytes, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  }
};

// The pixels, row by row (the image may be a view), and the size.
std::uint64_t HashPixels(const cv::Mat& image) {
  Fnv1a mix;
  const int size[2] = {image.rows, image.cols};
  mix(reinterpret_cast<const unsigned char*>(size), sizeof(size));
  for (int row = 0; row < image.rows; ++row) mix(image.ptr<unsigned char>(row), image.cols);
  return mix.hash;
}

// The bytes of the sidecar and of the graph, as 16 hex digits.
std::string HashFiles(const std::vector<std::string>& paths) {
  Fnv1a mix;
  for (const std::string& path : paths) {
    std::ifstream in(path, std::ios::binary);
    GLVL_CHECK_IO(in, "cannot read '" << path << "'");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    mix(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  }
  std::ostringstream hex;
  hex << std::hex << std::setw(16) << std::setfill('0') << mix.hash;
  return hex.str();
}

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int row = 0; row < a.rows; ++row) {
    if (std::memcmp(a.ptr(row), b.ptr(row), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

// Crops a 1 x C x h x w blob (of a padded_size input) to the part that covers `image_size`, as a
// C x rows x cols Mat.
cv::Mat CropBlob(const cv::Mat& blob, cv::Size image_size, cv::Size padded_size) {
  GLVL_CHECK(blob.dims == 4 && blob.size[0] == 1 && blob.type() == CV_32F);
  const int channels = blob.size[1], h = blob.size[2], w = blob.size[3];
  const int rows =
      std::min(h, (image_size.height * h + padded_size.height - 1) / padded_size.height);
  const int cols = std::min(w, (image_size.width * w + padded_size.width - 1) / padded_size.width);
  const int dims[3] = {channels, rows, cols};
  cv::Mat out(3, dims, CV_32F);
  for (int c = 0; c < channels; ++c) {
    const cv::Mat plane(h, w, CV_32F, const_cast<float*>(blob.ptr<float>(0, c)));
    cv::Mat target(rows, cols, CV_32F, out.ptr<float>(c));
    plane(cv::Rect(0, 0, cols, rows)).copyTo(target);
  }
  return out;
}

}  // namespace

DnnOutputs DnnModel::Impl::Forward(const cv::Mat& image) const {
  const int multiple = spec.input_multiple;
  const int padded_rows = (image.rows + multiple - 1) / multiple * multiple;
  const int padded_cols = (image.cols + multiple - 1) / multiple * multiple;
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 0, padded_rows - image.rows, 0, padded_cols - image.cols,
                     cv::BORDER_REPLICATE);
  const cv::Mat blob = cv::dnn::blobFromImage(padded, spec.input_scale);
  std::vector<cv::Mat> blobs;
  try {
    net.setInput(blob, "image");
    net.forward(blobs, output_names);
  } catch (const cv::Exception& e) {
    GLVL_THROW_IO(spec.onnx << ": OpenCV DNN failed on a " << padded_cols << "x" << padded_rows
                            << " input: " << e.what());
  }
  DnnOutputs outputs;
  outputs.image_size = image.size();
  outputs.padded_size = padded.size();
  std::size_t next = 0;
  for (const OutputSlot& slot : OutputSlots(spec)) {
    if (slot.name->empty()) continue;
    const cv::Mat& out = blobs[next++];
    GLVL_CHECK_ARG(out.dims == 4 && out.size[0] == 1,
                   spec.path << ": output '" << *slot.name << "' has " << out.dims
                             << " dimensions, expected 1 x C x H x W");
    outputs.*slot.map = CropBlob(out, image.size(), padded.size());
  }
  ++forward_passes;
  return outputs;
}

DnnModel::DnnModel(DnnModelSpec spec) : impl_(std::make_unique<Impl>()) {
  Impl& impl = *impl_;
  impl.spec = std::move(spec);
  const DnnModelSpec& s = impl.spec;
  GLVL_CHECK_IO(fs::is_regular_file(s.onnx),
                s.path << ": onnx = " << s.onnx << ": no such file"
                       << (s.model.rfind("glvl", 0) == 0 ? " (made by `make train`)" : ""));
  try {
    impl.net = cv::dnn::readNetFromONNX(s.onnx);
  } catch (const cv::Exception& e) {
    GLVL_THROW_IO(s.onnx << ": OpenCV DNN cannot load the graph: " << e.what());
  }
  GLVL_CHECK_IO(!impl.net.empty(), s.onnx << ": OpenCV DNN loaded an empty graph");
  impl.fingerprint = HashFiles({s.path, s.onnx});
  impl.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // Every output the sidecar names must be a layer of the graph.
  const std::vector<std::string> layers = impl.net.getLayerNames();
  for (const OutputSlot& slot : OutputSlots(s)) {
    if (slot.name->empty()) continue;
    GLVL_CHECK_ARG(std::find(layers.begin(), layers.end(), *slot.name) != layers.end(),
                   s.path << ": " << slot.key << " = '" << *slot.name << "' is not an output of "
                          << s.onnx
                          << "; its outputs: " << Join(impl.net.getUnconnectedOutLayersNames()));
    impl.output_names.push_back(*slot.name);
  }
  // A probe pass checks the channel counts.
  const cv::Mat probe(s.input_multiple, s.input_multiple, CV_8UC1, cv::Scalar(128));
  const DnnOutputs outputs = impl.Forward(probe);
  impl.forward_passes = 0;
  auto channels = [](const cv::Mat& map) { return map.empty() ? 0 : map.size[0]; };
  GLVL_CHECK_ARG(channels(outputs.semi) == s.cell * s.cell + 1,
                 s.path << ": semi = '" << s.semi << "' has " << channels(outputs.semi)
                        << " channels, expected cell * cell + 1 = " << s.cell * s.cell + 1);
  GLVL_CHECK_ARG(channels(outputs.desc) == s.descriptor_dim,
                 s.path << ": desc = '" << s.desc << "' has " << channels(outputs.desc)
                        << " channels, but descriptor_dim = " << s.descriptor_dim);
  GLVL_CHECK_ARG(s.heatmap.empty() || channels(outputs.heatmap) == 1,
                 s.path << ": heatmap = '" << s.heatmap << "' has " << channels(outputs.heatmap)
                        << " channels, expected 1");
  GLVL_CHECK_ARG(channels(outputs.global) == s.global_dim,
                 s.path << ": global = '" << s.global << "' has " << channels(outputs.global)
                        << " channels, but global_dim = " << s.global_dim);
}

DnnModel::~DnnModel() = default;

const DnnModelSpec& DnnModel::spec() const { return impl_->spec; }
const std::string& DnnModel::fingerprint() const { return impl_->fingerprint; }

long long DnnModel::ForwardPasses() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->forward_passes;
}

DnnOutputs DnnModel::Run(const cv::Mat& image) const {
  GLVL_CHECK_ARG(!image.empty() && image.type() == CV_8UC1,
                 impl_->spec.model << ": expected a non-empty 8-bit gray image");
  const std::uint64_t hash = HashPixels(image);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->last_image.empty() && hash == impl_->last_hash &&
      SamePixels(image, impl_->last_image)) {
    return impl_->last_outputs;
  }
  DnnOutputs outputs = impl_->Forward(image);
  impl_->last_hash = hash;
  impl_->last_image = image.clone();
  impl_->last_outputs = outputs;
  return outputs;
}

std::shared_ptr<const DnnModel> DnnModel::Get(const std::string& sidecar_path) {
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<const DnnModel>> cache;
  std::error_code error;
  fs::path canonical = fs::canonical(sidecar_path, error);
  const std::string key = error ? sidecar_path : canonical.string();
  std::lock_guard<std::mutex> lock(mutex);
  if (std::shared_ptr<const DnnModel> model = cache[key].lock()) return model;
  std::shared_ptr<const DnnModel> model(new DnnModel(DnnModelSpec::Load(sidecar_path)));
  cache[key] = model;
  return model;
}

}  // namespace glvl
