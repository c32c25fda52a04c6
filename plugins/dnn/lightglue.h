// The "lightglue" matcher: LightGlue (Lindenberger, Sarlin, Pollefeys, ICCV 2023), attention
// over both images' keypoints and descriptors, run through OpenCV DNN on the CPU from an ONNX
// graph and its sidecar file (plugins/dnn/README.md, "Matchers"). The bundled model is LighterGlue,
// the LightGlue that XFeat's authors trained for XFeat descriptors (6 layers, 96 dimensions).
//
//   RegisterDnnPlugin(&DetectorRegistry(), &GlobalDescriptorRegistry(), &MatcherRegistry());
//   Config block = Config::Parse("name: lightglue\nmodel: xfeat_lighterglue\n");
//   std::unique_ptr<Matcher> matcher = MatcherRegistry().Create(block);
//   std::vector<cv::DMatch> matches = matcher->Match(frame_features, patch_features);
//
// Unlike a nearest-neighbour matcher it sees where the keypoints are: positions are normalised by
// each side's Features::extent (the image or map window they were found in), so a matcher and a
// detector of the same model must be paired (XFeat's 64-dimensional descriptors for LighterGlue).
// DMatch::distance is 1 - the match probability. Match() may be called from several threads:
// forward passes are serialised by a mutex per matcher.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

struct LightGlueOptions {
  // A bundled matcher model name (xfeat_lighterglue) or the path of a sidecar .yaml file.
  std::string model = "xfeat_lighterglue";
  // Keypoints per image that enter the attention, the strongest first (detectors return them in
  // that order). The cost grows with the product of the two counts. > 0.
  int max_keypoints = 1024;
  // Match probability a pair must exceed, in [0, 1); negative: the sidecar's (0.1).
  double min_confidence = -1;

  // False, with a message such as "LightGlueOptions.max_keypoints = 0, must be > 0".
  bool IsValid(std::string* error) const;

  // Reads every field from `block` (absent keys keep their defaults and are written back),
  // accepts `name`, and throws std::invalid_argument on any other key or an invalid value. Does
  // not load the model.
  static LightGlueOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, LightGlueOptions* o);

// A matcher model's sidecar file (`kind: matcher`; plugins/dnn/README.md, "Matchers").
struct LightGlueModelSpec {
  std::string path;   // the sidecar file, as given
  std::string model;  // its name ("xfeat_lighterglue")
  std::string onnx;   // the graph, resolved against the sidecar's folder
  int descriptor_dim = 0;       // the descriptors it takes; > 0
  double min_confidence = 0.1;  // default match probability threshold, in [0, 1)

  bool IsValid(std::string* error) const;
  // Reads a sidecar file. Throws std::runtime_error when it cannot be read, and
  // std::invalid_argument naming the file and key on an unknown or missing key, a `kind` other
  // than matcher, or a value out of range.
  static LightGlueModelSpec Load(const std::string& path);
};

// The raw outputs of the graph: its last layer's matching head.
struct LightGlueOutputs {
  cv::Mat sim;  // N0 x N1 CV_32F: similarity of the projected descriptors
  cv::Mat z0;   // N0 x 1 CV_32F: matchability logits of image 0's keypoints
  cv::Mat z1;   // N1 x 1
};

// A loaded matcher graph. Run() is thread-safe (one forward pass at a time).
class LightGlueModel {
 public:
  // Loads the sidecar and its graph: std::runtime_error naming the file when the graph is missing
  // or unreadable, std::invalid_argument when it lacks the outputs sim, z0 and z1.
  explicit LightGlueModel(const std::string& sidecar_path);
  ~LightGlueModel();
  LightGlueModel(const LightGlueModel&) = delete;
  LightGlueModel& operator=(const LightGlueModel&) = delete;

  const LightGlueModelSpec& spec() const;

  // Runs the graph on normalised keypoints (N x 2 CV_32F, see NormalizedKeypoints()) and
  // descriptors (N x descriptor_dim CV_32F) of each image; N >= 1, and N0 and N1 may differ.
  LightGlueOutputs Run(const cv::Mat& kpts0, const cv::Mat& kpts1, const cv::Mat& desc0,
                       const cv::Mat& desc1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The first `count` keypoints of `features` as LightGlue's normalised positions, N x 2 CV_32F:
// (p - c) / (max(w, h) / 2) with c the centre and w, h the size of features.extent (of the
// keypoints' bounding box when the extent is empty).
cv::Mat NormalizedKeypoints(const Features& features, int count);

// Registers "lightglue" (LightGlueOptions) in `registry`. Idempotent. Creating one loads its
// model; an unknown or missing model or a sidecar that is not a matcher's throws then.
void RegisterLightGlueMatcher(Registry<Matcher>* registry);

}  // namespace glvl
