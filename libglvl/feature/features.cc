#include "libglvl/feature/features.h"

namespace glvl {

const char* DescriptorNormName(DescriptorNorm norm) {
  switch (norm) {
    case DescriptorNorm::kL2:
      return "L2";
    case DescriptorNorm::kHamming:
      return "Hamming";
  }
  return "unknown";
}

int DescriptorType(DescriptorNorm norm) {
  return norm == DescriptorNorm::kHamming ? CV_8U : CV_32F;
}

Features FirstFeatures(const Features& features, std::size_t count) {
  if (count >= features.size()) return features;
  Features first;
  first.keypoints.assign(features.keypoints.begin(), features.keypoints.begin() + count);
  first.descriptors = features.descriptors.rowRange(0, static_cast<int>(count));
  first.norm = features.norm;
  first.extent = features.extent;
  return first;
}

}  // namespace glvl
