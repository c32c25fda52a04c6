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

}  // namespace glvl
