// The learned models of the "dnn" plugin: a sidecar file that describes an ONNX graph, and the
// runner that executes it through OpenCV DNN on the CPU.
//
// One graph contract serves every model (XFeat, our GLVL encoder; plugins/dnn/README.md): the
// graph takes a 1x1xHxW float image (gray * input_scale) and ends at raw maps; everything after
// (softmax, depth-to-space, NMS, descriptor sampling, normalisation, GeM) runs in C++
// (dnn_postprocess.h). The detector and retriever of plugins/dnn/dnn.h share one DnnModel per
// sidecar file, and it keeps the outputs of the last image, so that detecting and describing the
// same image costs one forward pass.
//
//   std::shared_ptr<const DnnModel> model = DnnModel::Get(ResolveDnnModel("xfeat"));
//   DnnOutputs outputs = model->Run(gray);   // outputs.semi: 65 x ceil(H/8) x ceil(W/8)
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace glvl {

// How dense descriptor maps are sampled at keypoints.
enum class DnnSampling { kBilinear, kBicubic };

// A model's sidecar YAML file (plugins/dnn/models/<name>.yaml). The keys and their meaning are
// documented in plugins/dnn/README.md; the defaults here are those of the optional keys.
struct DnnModelSpec {
  std::string path;   // the sidecar file, as given
  std::string model;  // its name ("xfeat")
  std::string onnx;   // the graph, resolved against the sidecar's folder
  // Network input = gray (0..255) * input_scale. > 0.
  double input_scale = 1.0 / 255.0;
  // The image is padded (bottom/right, replicated border) to a multiple of this. >= 1.
  int input_multiple = 32;
  // Output stride of the semi and desc maps, pixels per cell side. >= 1.
  int cell = 8;
  // Output names: semi (cell*cell + 1 logits per cell, dustbin last) and desc are required;
  // heatmap (reliability in [0, 1] at the cell stride) and global (a non-negative feature map
  // for GeM) are optional ("" = none).
  std::string semi = "semi";
  std::string desc = "desc";
  std::string heatmap;
  std::string global;
  // GeM exponent of the retriever. > 0.
  double gem_p = 3.0;
  // Channels of desc, and of global (0 when there is none). desc: > 0.
  int descriptor_dim = 0;
  int global_dim = 0;
  // Optional keys of the post-processing; the detector's options may override the first two.
  // Keypoint probability (softmax over cell*cell + 1) a keypoint must exceed. In [0, 1).
  double detection_threshold = 0.015;
  // Non-maximum suppression over a (2 * nms_radius + 1)^2 window of the full-resolution
  // probability map. >= 0 (0: none).
  int nms_radius = 4;
  // Descriptor interpolation at keypoints (PyTorch grid_sample conventions, zero padding).
  DnnSampling descriptor_sampling = DnnSampling::kBilinear;
  // L2-normalise the dense descriptor map per cell before sampling (XFeat, SuperPoint); the
  // sampled descriptors are always L2-normalised.
  bool normalize_dense = false;

  // False, with a message naming the file and key ("xfeat.yaml: cell = 0, must be >= 1").
  bool IsValid(std::string* error) const;

  // Reads a sidecar file. Throws std::runtime_error when it cannot be read, and
  // std::invalid_argument naming the file and key on an unknown key, a missing required key
  // (model, onnx, descriptor_dim), a value of the wrong type or out of range.
  static DnnModelSpec Load(const std::string& path);
};

// The folder of the bundled models: $GLVL_MODEL_DIR when set; else the source tree's
// plugins/dnn/models when it exists (a build tree); else the installed share/glvl/models.
std::string DnnModelDir();

// The bundled model names: xfeat (pretrained, exported by plugins/dnn/xfeat/export_xfeat.py),
// glvl_joint and glvl_separate (trained by plugins/dnn/training/).
std::vector<std::string> BundledDnnModels();

// The sidecar path of `model`: a bundled name (a word without '/' or a .yaml/.yml ending) is
// DnnModelDir()/<name>.yaml; anything else is a path to a sidecar file. Throws
// std::invalid_argument, prefixed with `where` (the config key), when the file does not exist,
// saying which models the folder has.
std::string ResolveDnnModel(const std::string& model, const std::string& where = "model");

// The raw outputs of one forward pass, cropped to the image: each a 3-D CV_32F Mat of
// channels x rows x cols (rows = ceil(image rows * map rows / padded rows), cols likewise), empty
// when the sidecar names no such output.
struct DnnOutputs {
  cv::Mat semi;
  cv::Mat desc;
  cv::Mat heatmap;
  cv::Mat global;
  cv::Size image_size;   // the image's size
  cv::Size padded_size;  // the size the network ran at
};

// A loaded model. Run() is thread-safe: one forward pass at a time (cv::dnn::Net is not
// thread-safe), guarded by a mutex.
class DnnModel {
 public:
  // The model of sidecar `sidecar_path`, loaded once per process and shared while any user holds
  // it (cached by canonical path). Loading reads the sidecar (DnnModelSpec::Load), the ONNX graph
  // (std::runtime_error naming the file when missing or unreadable), and runs a probe forward pass
  // that checks the output names and channel counts against the sidecar (std::invalid_argument
  // naming the sidecar, the key and the graph's layer names).
  static std::shared_ptr<const DnnModel> Get(const std::string& sidecar_path);

  ~DnnModel();
  DnnModel(const DnnModel&) = delete;
  DnnModel& operator=(const DnnModel&) = delete;

  const DnnModelSpec& spec() const;
  // A hash of the sidecar's and the graph's bytes (16 hex digits): what a feature or descriptor
  // computed with this model depends on beyond its options.
  const std::string& fingerprint() const;

  // Runs the graph on `image` (CV_8UC1, not empty). The outputs of the last image are kept: the
  // same pixels again (compared exactly, after a hash) return them without a forward pass. The
  // returned maps share the cache's buffers: read them, or clone before writing.
  DnnOutputs Run(const cv::Mat& image) const;

  // Forward passes run so far (cache hits excluded); for tests and timing.
  long long ForwardPasses() const;

 private:
  explicit DnnModel(DnnModelSpec spec);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
