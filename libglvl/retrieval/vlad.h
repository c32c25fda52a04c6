// The "vlad" retriever: VLAD (Jegou et al. 2010) over the detector's local descriptors.
//
// Why VLAD: it reuses the local features the matcher needs anyway, so describing a frame costs
// one nearest-centre assignment per keypoint, not another network or image pass; pooling the
// residuals is orderless, so it inherits the rotation invariance of SIFT and ORB, which matters
// for frames at any heading; and the vocabulary is learned by k-means on the map itself, so no
// training data is needed. Normalised as in Arandjelovic and Zisserman (2013, "All about VLAD"):
// per-cluster intra-normalisation, then signed square root, then L2. Binary descriptors (ORB)
// are unpacked to 0/1 floats before clustering.
#pragma once

#include <string>

#include "libglvl/retrieval/global_descriptor.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

struct VladOptions {
  // Visual words of the vocabulary (k-means centres). More words separate places better but the
  // descriptor grows as words x descriptor size. >= 2.
  int words = 64;
  // Local descriptors sampled from the map's patches to learn the vocabulary. >= words.
  int training_samples = 60000;
  // k-means iterations (cv::kmeans, k-means++ initialisation). >= 1.
  int iterations = 15;
  // Exponent of the signed power normalisation; 0.5 is the signed square root, 1 turns it off.
  // In (0, 1].
  double power = 0.5;

  bool IsValid(std::string* error) const;
  static VladOptions FromConfig(Config& block);
  Config ToConfig() const;
};
void Bind(Config& block, VladOptions* o);

}  // namespace glvl
