// The "dnn" plugins: learned local features (detector "dnn"), a learned global descriptor
// (retriever "dnn") and learned matching (matcher "lightglue", plugins/dnn/lightglue.h), run
// through OpenCV DNN on the CPU from an ONNX graph and its sidecar file.
//
//   RegisterDnnPlugin(&DetectorRegistry(), &GlobalDescriptorRegistry(), &MatcherRegistry());
//   Config block = Config::Parse("name: dnn\nmodel: xfeat\nmax_features: 2000\n");
//   std::unique_ptr<Detector> xfeat = DetectorRegistry().Create(block);
//
// `model` is a bundled model (xfeat; glvl_joint and glvl_separate once trained), looked up in
// DnnModelDir() (plugins/dnn/dnn_model.h), or the path of a sidecar .yaml file. The graph
// contract, the sidecar keys and how to add a model are in plugins/dnn/README.md. A detector and
// a retriever of the same model share one loaded network and its outputs for the last image, so
// that the localizer's detect-then-describe of a frame costs one forward pass.
//
// Descriptors are CV_32F, L2-normalised, compared with the L2 norm. Detect() and Describe() may
// be called from several threads: forward passes are serialised by a mutex per model.
#pragma once

#include <string>

#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/retrieval/global_descriptor.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/registry.h"

namespace glvl {

struct DnnDetectorOptions {
  // A bundled model name (xfeat, glvl_joint, glvl_separate) or the path of a sidecar .yaml file.
  std::string model = "xfeat";
  // Keep at most this many features, highest score first. > 0.
  int max_features = 2000;
  // Keypoint probability a keypoint must exceed, in [0, 1); negative: the model's sidecar value
  // (XFeat's is 0.05, the GLVL encoder's 0.015 unless its sidecar says otherwise).
  double detection_threshold = -1;
  // Non-maximum suppression radius in pixels ((2 r + 1)^2 window), >= 0 (0: none); negative: the
  // model's sidecar value (XFeat's 2, the GLVL encoder's 4).
  int nms_radius = -1;

  // False, with a message such as "DnnDetectorOptions.max_features = 0, must be > 0".
  bool IsValid(std::string* error) const;

  // Reads every field from `block` (absent keys keep their defaults and are written back),
  // accepts `name`, and throws std::invalid_argument on any other key (listing the known ones)
  // or an invalid value. Does not load the model.
  static DnnDetectorOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, DnnDetectorOptions* o);

struct DnnRetrieverOptions {
  // A bundled model name or the path of a sidecar .yaml file, as for the detector.
  std::string model = "xfeat";
  // GeM exponent (> 0); 0: the model's sidecar gem_p (the learned p for the GLVL encoder).
  double gem_p = 0;

  bool IsValid(std::string* error) const;
  static DnnRetrieverOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, DnnRetrieverOptions* o);

// Registers the "dnn" detector (DnnDetectorOptions) in `detectors`, the "dnn" retriever
// (DnnRetrieverOptions) in `retrievers` and the "lightglue" matcher (LightGlueOptions) in
// `matchers`; any may be null. Idempotent. Creating one loads its model: an unknown or missing
// model, a sidecar with an unknown key or an output name that is not in the graph throw then,
// naming the file and key.
void RegisterDnnPlugin(Registry<Detector>* detectors, Registry<GlobalDescriptor>* retrievers,
                       Registry<Matcher>* matchers = nullptr);

}  // namespace glvl
