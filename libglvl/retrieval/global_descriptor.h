// GlobalDescriptor: one vector per image, so that map patches can be ranked against a frame.
//
// Retrievers register by name in GlobalDescriptorRegistry() (kind "retriever"). Built in,
// through RegisterBuiltinRetrievers():
//  - "exhaustive": no descriptor; every patch is a candidate (the paper's "no retrieval" row).
//  - "vlad": VLAD over the detector's own local descriptors (see vlad.h).
// Learned retrievers (plugins/dnn) describe the pixels instead.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/util/binary_io.h"
#include "libglvl/util/registry.h"

namespace glvl {

class GlobalDescriptor {
 public:
  virtual ~GlobalDescriptor() = default;

  // The registered name ("vlad").
  virtual std::string Name() const = 0;

  // True when an image turned by any angle gets the same descriptor (VLAD pools rotation-invariant
  // local features). The Localizer turns frames north up for one that is not.
  virtual bool RotationInvariant() const { return true; }
  // What the descriptors depend on beyond the config block (see Detector::Fingerprint()).
  virtual std::string Fingerprint() const { return ""; }
  // True when the descriptor learns from the map (VLAD's vocabulary). Train() is then called
  // once, when an index is built, before any Describe().
  virtual bool NeedsTraining() const { return false; }
  // Learns from the local features of the map's patches; deterministic for a given `seed`.
  virtual void Train(const std::vector<Features>& /*patch_features*/, int /*seed*/) {}

  // False when Describe() reads only the local features, never the image (VLAD): an index build
  // then keeps no patch pixels for the pass after Train().
  virtual bool DescribesPixels() const { return true; }
  // True when Describe() may be called from several threads at once (VLAD: it reads only its
  // vocabulary): an index build then describes its patches in parallel. False (the default) for
  // one whose calls share state, as an OpenCV DNN network does.
  virtual bool ConcurrentDescribe() const { return false; }

  // Describes one image (8-bit gray) given its local features: an L2-normalised CV_32F row, so
  // that the dot product of two descriptors is their cosine similarity. An empty Mat means the
  // retriever does not rank: every patch is a candidate.
  virtual cv::Mat Describe(const cv::Mat& image, const Features& features) const = 0;

  // The learned state, stored in and restored from the index file.
  virtual void Save(BinaryWriter* /*out*/) const {}
  virtual void Load(BinaryReader* /*in*/) {}
};

// The registry of retrievers (kind "retriever").
Registry<GlobalDescriptor>& GlobalDescriptorRegistry();

// Registers "exhaustive" and "vlad". Idempotent.
void RegisterBuiltinRetrievers(Registry<GlobalDescriptor>* registry);

}  // namespace glvl
