// DescriptorReduction: global descriptors projected onto their leading principal components and
// whitened (Jegou and Chum 2012, "Negative evidence and co-occurrences in image retrieval: the
// benefit of PCA and whitening"), so that a region's index keeps a few hundred floats per patch
// instead of VLAD's 8192 and ranks them in a fraction of the time.
//
// Learned from a sample of the map's own patch descriptors (principal components by LAPACK's
// eigensolver, for the leading ones alone). Each reduced row is
// L2-normalised again, so that the dot product of two reduced descriptors stays a cosine
// similarity (PatchIndex::TopK).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "libglvl/util/binary_io.h"

namespace glvl {

class DescriptorReduction {
 public:
  // No reduction: Apply() returns its input.
  DescriptorReduction() = default;

  // Learns from `samples` (one L2-normalised descriptor per CV_32F row, more rows than `dims`)
  // the `dims` leading principal components; with `whiten`, each is divided by the square root of
  // its variance (floored at 1e-6 of the first), so that every component weighs the same.
  static DescriptorReduction Fit(const cv::Mat& samples, int dims, bool whiten);

  bool empty() const { return projection_.empty(); }
  // The descriptor lengths before and after (0 for none).
  int input_dims() const { return projection_.cols; }
  int output_dims() const { return projection_.rows; }

  // Each row of `rows` (input_dims() floats) reduced, then L2-normalised (a zero row stays
  // zero); `rows` itself when empty().
  cv::Mat Apply(const cv::Mat& rows) const;

  // Stored in the index file after the descriptors; Load() checks shapes and values, naming
  // `where`.
  void Save(BinaryWriter* out) const;
  static DescriptorReduction Load(BinaryReader* in, const std::string& where);

 private:
  cv::Mat mean_;        // 1 x input_dims, CV_32F
  cv::Mat projection_;  // output_dims x input_dims, CV_32F: components, whitened when asked
};

}  // namespace glvl
