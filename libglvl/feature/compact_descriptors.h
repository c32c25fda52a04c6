// CompactDescriptors: descriptor rows kept in about a quarter of the memory, as COLMAP keeps SIFT
// descriptors as bytes, for an index whose local features are most of its size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/features.h"
#include "libglvl/util/binary_io.h"
#include "libglvl/util/options.h"

namespace glvl {

// How float (kL2) rows are kept (IndexOptions::local_descriptors):
//  - kBytes: one byte per element with an affine map per row: code = round((v - low) / step),
//    step = (row's highest - lowest) / 255, so every decoded element is within step / 2 of the
//    original. That is 1/510 of the row's range: for RootSIFT (values in [0, 1], rows spanning
//    about 0.4) 0.0008, as COLMAP keeps SIFT; for XFeat's unit-length rows of 64 about 0.001,
//    which costs its matcher fits: the tracked demo kept 2 map fixes of 4 (session 13).
//  - kHalf: a half float (IEEE binary16, CV_16F) per element, within 2^-11 of it relative (hloc
//    keeps learned features so): two bytes a value.
// Binary (kHamming) rows are bytes already and are kept as they are, exactly, either way.
enum class DescriptorPrecision { kBytes, kHalf };
constexpr EnumName<DescriptorPrecision> kDescriptorPrecisionNames[] = {
    {DescriptorPrecision::kBytes, "bytes"}, {DescriptorPrecision::kHalf, "half"}};

class CompactDescriptors {
 public:
  CompactDescriptors() = default;
  // Encodes `descriptors`: rows of DescriptorType(norm) (zero rows allowed); kL2 rows with
  // `precision`.
  CompactDescriptors(const cv::Mat& descriptors, DescriptorNorm norm,
                     DescriptorPrecision precision = DescriptorPrecision::kBytes);

  int rows() const { return codes_.rows; }
  int cols() const { return codes_.cols; }
  DescriptorNorm norm() const { return norm_; }
  // kHamming rows: kBytes.
  DescriptorPrecision precision() const { return precision_; }
  // Bytes held: the codes, and for kL2 in bytes two floats a row.
  std::size_t bytes() const {
    return codes_.total() * codes_.elemSize() + ranges_.total() * ranges_.elemSize();
  }

  // Row `row`, decoded into `out` (a row of cols() elements of DescriptorType(norm())).
  void DecodeRow(int row, cv::Mat out) const;
  // Every row, decoded: rows() x cols() of DescriptorType(norm()).
  cv::Mat Decode() const;
  // A float query (cols() values) prepared for Dot() against kL2 rows in bytes: its values
  // rounded to integers of one step, as many levels as a row's integer sum allows without
  // overflow (2^31 / (255 x cols()), at most 32,767: 8,224 for 1,024 values), and its sum.
  struct Query {
    std::vector<std::int16_t> values;
    float step = 0;  // a query value is about values[i] * step, within step / 2
    float sum = 0;   // of the query as given
  };
  Query Prepare(const float* query) const;
  // kL2 in bytes: the dot product of row `row`, decoded, with a prepared query, without decoding
  // it: low * sum + range step * (codes . values) * query step, the inner product in integers
  // (2.4 times faster than in floats on SSE2; on a region's 1,024 values within about 1e-4 of
  // the float product). This is how a region's index scores its reduced global descriptors
  // (PatchDescriptors::Rank).
  float Dot(int row, const Query& query) const;

  // `more`'s rows after these (the same cols(), norm() and precision(), or this one empty).
  void Append(const CompactDescriptors& more);

  // The codes and, for kL2 in bytes, the ranges (otherwise none), as two matrices.
  void Save(BinaryWriter* out) const;
  // Reads what Save() wrote for `norm`, in either precision (the codes' type says which); throws
  // std::runtime_error naming `where` when the two matrices do not have the shapes and types
  // Save() writes, or a range or half float is not finite.
  static CompactDescriptors Load(BinaryReader* in, DescriptorNorm norm, const std::string& where);

 private:
  DescriptorNorm norm_ = DescriptorNorm::kL2;
  DescriptorPrecision precision_ = DescriptorPrecision::kBytes;
  cv::Mat codes_;   // rows x cols CV_8U, or CV_16F for kL2 in half floats
  cv::Mat ranges_;  // kL2 in bytes: rows x 2 CV_32F (lowest value, step); otherwise empty
};

}  // namespace glvl
