#include "libglvl/localization/presets.h"

#include <string>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {
namespace {

// Each stage's configurations, named as hloc names its extractor and matcher confs; a preset
// composes one of each (Preset()). Only what differs from the defaults is written; Localizer fills
// in the rest and a run writes the resolved config beside its outputs.
namespace detectors {
constexpr const char* kSift = "{name: sift, max_features: 2500, contrast_threshold: 0.01}";
constexpr const char* kOrb = "{name: orb, max_features: 2000, fast_threshold: 10}";
constexpr const char* kXfeat = "{name: dnn, model: xfeat, max_features: 2000}";
constexpr const char* kGlvlJoint = "{name: dnn, model: glvl_joint, max_features: 2000}";
constexpr const char* kGlvlSeparate = "{name: dnn, model: glvl_separate, max_features: 2000}";
}  // namespace detectors

namespace matchers {
// The ratio test one way: RootSIFT, whose nearest neighbours are distinctive enough.
constexpr const char* kRatio = "{name: bruteforce, ratio: 0.9, mutual: false}";
// With the mutual check: binary and learned descriptors, whose nearest neighbours are more
// ambiguous.
constexpr const char* kMutualRatio = "{name: bruteforce, ratio: 0.9, mutual: true}";
constexpr const char* kLightGlue = "{name: lightglue, max_keypoints: 512}";
}  // namespace matchers

namespace retrievers {
constexpr const char* kVlad = "{name: vlad, words: 64}";
constexpr const char* kExhaustive = "{name: exhaustive}";
constexpr const char* kGlvlJoint = "{name: dnn, model: glvl_joint}";
constexpr const char* kGlvlSeparate = "{name: dnn, model: glvl_separate}";
}  // namespace retrievers

// XFeat's descriptors kept as half floats in the index: a byte per value cost its matcher fits
// (the tracked demo kept 2 map fixes of 4; CompactDescriptors).
constexpr const char* kXfeatDescriptors = "local_descriptors: half";
// An exhaustive retriever matches every patch.
constexpr const char* kAllPatches = "localizer: {top_k: 0}\n";
// ORB's binary descriptors give more chance matches: it asks for more inliers than the default.
constexpr const char* kOrbInliers = "ransac: {min_inliers: 12}\n";
// The GLVL heads' keypoints are coarse and their fits have 10-25 inliers whose residuals the
// RANSAC threshold cuts short, so the covariance understates the error 3-5 times: the uncertainty
// scale 4.5 puts about two thirds of their simulated fixes within sigma_m
// (bench/results/2026-12-15.md; 7% with the default 1).
constexpr const char* kGlvlUncertainty = "localizer: {uncertainty_scale: 4.5}\n";

struct PresetEntry {
  const char* name;
  const char* description;
  const char* detector;
  const char* matcher;
  const char* retriever;
  std::string rest = "";  // the other blocks, YAML
};

// Only what differs from the defaults is written; Localizer fills in the rest and a run writes
// the resolved config beside its outputs.
//
// The numbers are tuned on the benchmark (bench/README.md, bench/results/). 2500 RootSIFT features
// matched one way with the ratio test (no mutual check) take a turku frame in 0.14 s; 4000 with
// the mutual check took 0.4-0.6 s, 80% of it brute-force matching 4000 x 4000 descriptors twice,
// for the same share of frames within 5 m and median error (timed with cv::BFMatcher; the
// bruteforce matcher now computes L2 distances from matrix products, 1.5-3.1x faster). ORB,
// cheap to detect and to match, keeps 2000 features and the mutual check (binary descriptors give
// more ambiguous nearest neighbours). The index stays at 0.25 m/px: coarser ones are faster
// still, but lose brighton frames, and the scale search (no altitude) then misses the
// half-map-pixel accuracy of tests/localization. The exhaustive presets use their retrieval
// twin's detector, matcher and index, so that the two differ only in the retrieval.
const PresetEntry kPresets[] = {
    // The default (the first entry), chosen on the cross-date benchmark scenes (issue 12: a
    // user's map is always older than the flight and from another sensor): XFeat's features
    // matched by LightGlue (LighterGlue) find most frames rendered from a map of another date,
    // where RootSIFT finds few (bench/results/). LightGlue costs 0.3-0.4 s a pair on 2 cores, so
    // the top 10 candidates of every turn are screened with mutual nearest neighbours of their
    // 1000 strongest features and only the best pair goes to LightGlue; a screen with 40 inliers
    // is taken as it is. The index is read at the map's own resolution (upsample 1; XFeat has no
    // scale space, and frames of another date match a coarse map best at its own resolution),
    // with a finer level (upsample 2) for frames that would have fewer than 240 px across there
    // (a low flight over a coarse map).
    {"xfeat-lightglue",
     "XFeat + LightGlue behind a nearest-neighbour screen: robust to a map of another date (the "
     "default)",
     detectors::kXfeat, matchers::kLightGlue, retrievers::kVlad,
     std::string("index: {upsample: 1, fine_upsample: 2, ") + kXfeatDescriptors + "}\n" +
         "localizer: {top_k: 10, early_exit_inliers: 40}\n"
         "screen: {keep: 1, max_features: 1000}\n"},
    {"sift", "VLAD retrieval + RootSIFT matching: accurate and fast on a map of the same date",
     detectors::kSift, matchers::kRatio, retrievers::kVlad},
    {"orb", "VLAD retrieval + ORB matching: fastest, less accurate", detectors::kOrb,
     matchers::kMutualRatio, retrievers::kVlad, kOrbInliers},
    {"sift-exhaustive", "no retrieval: every patch matched with RootSIFT (the paper's baseline)",
     detectors::kSift, matchers::kRatio, retrievers::kExhaustive, kAllPatches},
    {"orb-exhaustive", "no retrieval: every patch matched with ORB", detectors::kOrb,
     matchers::kMutualRatio, retrievers::kExhaustive, std::string(kOrbInliers) + kAllPatches},
    // The learned presets (plugins/dnn). They are not rotation invariant: the localizer turns
    // frames north up by their heading, or searches turns (rotation_step_deg). XFeat's VLAD
    // retrieval reuses the XFeat descriptors, as sift's does: the "dnn" retriever over XFeat's map
    // (no global head) localized the same simulated frames but doubles the index's forward passes.
    // The glvl presets need the trained models (plugins/dnn/models/glvl_*.onnx, `make train`);
    // without them a run stops with an error that names the missing file.
    {"dnn-xfeat", "VLAD retrieval + XFeat matching (learned, pretrained)", detectors::kXfeat,
     matchers::kMutualRatio, retrievers::kVlad,
     std::string("index: {") + kXfeatDescriptors + "}\n"},
    {"dnn-glvl", "GLVL encoder, jointly trained: learned retrieval + learned matching",
     detectors::kGlvlJoint, matchers::kMutualRatio, retrievers::kGlvlJoint, kGlvlUncertainty},
    {"dnn-glvl-separate", "GLVL encoder, non-joint ablation: one encoder per objective",
     detectors::kGlvlSeparate, matchers::kMutualRatio, retrievers::kGlvlSeparate,
     kGlvlUncertainty},
    {"dnn-glvl-sift", "GLVL learned retrieval + RootSIFT matching", detectors::kSift,
     matchers::kRatio, retrievers::kGlvlJoint},
};

// The preset's config as YAML: its detector, matcher and retriever, then the rest.
std::string PresetYaml(const PresetEntry& entry) {
  return std::string("detector: ") + entry.detector + "\nmatcher: " + entry.matcher +
         "\nretriever: " + entry.retriever + "\n" + entry.rest;
}

}  // namespace

std::vector<PresetInfo> Presets() {
  std::vector<PresetInfo> presets;
  for (const PresetEntry& entry : kPresets) presets.push_back({entry.name, entry.description});
  return presets;
}

std::string DefaultPresetName() { return kPresets[0].name; }

Config Preset(const std::string& name) {
  std::vector<std::string> names;
  for (const PresetEntry& entry : kPresets) {
    if (name == entry.name) return Config::Parse(PresetYaml(entry), "preset '" + name + "'");
    names.push_back(entry.name);
  }
  GLVL_THROW_ARG("unknown preset '" << name << "'; presets: " << Join(names));
}

Config ResolveConfig(Config user, const std::string& preset_name) {
  std::string name = preset_name;
  if (user.Has("preset")) {
    const std::string in_file = user.Require<std::string>("preset");
    GLVL_CHECK_ARG(name.empty() || name == in_file,
                   user.Where("preset") << " = '" << in_file << "' but the preset '" << name
                                        << "' was asked for; give one of them");
    name = in_file;
  }
  if (name.empty()) name = DefaultPresetName();
  Config config = Preset(name);
  config.Merge(user);
  config.Set("preset", name);
  return config;
}

}  // namespace glvl
