// CompactDescriptors: descriptor rows kept in about a quarter of the memory, as COLMAP keeps SIFT
// descriptors as bytes, for an index whose local features are most of its size.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/util/binary_io.h"

namespace glvl {

// Float (kL2) rows become one byte per element with an affine map per row: code = round((v - low)
// / step), step = (row's highest - lowest) / 255, so every decoded element is within step / 2 of
// the original. That is 1/510 of the row's range: for RootSIFT (values in [0, 1], rows spanning
// about 0.4) 0.0008; for XFeat's unit-length rows of 64 about 0.001. Binary (kHamming) rows are
// bytes already and are kept as they are, exactly.
class CompactDescriptors {
 public:
  CompactDescriptors() = default;
  // Encodes `descriptors`: rows of DescriptorType(norm) (zero rows allowed).
  CompactDescriptors(const cv::Mat& descriptors, DescriptorNorm norm);

  int rows() const { return codes_.rows; }
  int cols() const { return codes_.cols; }
  DescriptorNorm norm() const { return norm_; }
  // Bytes held: the codes, and for kL2 two floats a row.
  std::size_t bytes() const { return codes_.total() + ranges_.total() * ranges_.elemSize(); }

  // Row `row`, decoded into `out` (a row of cols() elements of DescriptorType(norm())).
  void DecodeRow(int row, cv::Mat out) const;
  // Every row, decoded: rows() x cols() of DescriptorType(norm()).
  cv::Mat Decode() const;
  // kL2: the dot product of row `row`, decoded, with `query` (cols() floats; its sum is
  // `query_sum`), without decoding it: low * query_sum + step * (codes . query). This is how a
  // region's index scores its reduced global descriptors (PatchDescriptors::Rank).
  float Dot(int row, const float* query, float query_sum) const;

  // `more`'s rows after these (the same cols() and norm(), or this one empty).
  void Append(const CompactDescriptors& more);

  // The codes and, for kL2, the ranges, as two matrices.
  void Save(BinaryWriter* out) const;
  // Reads what Save() wrote for `norm`; throws std::runtime_error naming `where` when the two
  // matrices do not have the shapes and types Save() writes, or a range is not finite.
  static CompactDescriptors Load(BinaryReader* in, DescriptorNorm norm, const std::string& where);

 private:
  DescriptorNorm norm_ = DescriptorNorm::kL2;
  cv::Mat codes_;   // rows x cols CV_8U
  cv::Mat ranges_;  // kL2: rows x 2 CV_32F (lowest value, step); kHamming: empty
};

}  // namespace glvl
