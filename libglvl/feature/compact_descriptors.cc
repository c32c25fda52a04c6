#include "libglvl/feature/compact_descriptors.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "libglvl/util/check.h"

namespace glvl {

CompactDescriptors::CompactDescriptors(const cv::Mat& descriptors, DescriptorNorm norm,
                                       DescriptorPrecision precision)
    : norm_(norm) {
  GLVL_CHECK_ARG(descriptors.empty() || descriptors.type() == DescriptorType(norm),
                 "CompactDescriptors: " << DescriptorNormName(norm) << " descriptors must be of "
                                        << "type " << DescriptorType(norm) << ", got "
                                        << descriptors.type());
  if (norm == DescriptorNorm::kHamming) {
    codes_ = descriptors.empty() ? cv::Mat(0, descriptors.cols, CV_8U) : descriptors.clone();
    return;
  }
  precision_ = precision;
  if (precision == DescriptorPrecision::kHalf) {
    // A half float holds up to 65504: a larger value would be saved as infinity and the index
    // then refused as corrupt when it loads.
    GLVL_CHECK_ARG(descriptors.empty() || cv::checkRange(descriptors, true, nullptr, -65504, 65504),
                   "CompactDescriptors: a descriptor value is not finite or beyond +-65504, the "
                   "range of half floats (index.local_descriptors: half); use bytes");
    codes_.create(descriptors.rows, descriptors.cols, CV_16F);
    if (!descriptors.empty()) descriptors.convertTo(codes_, CV_16F);
    return;
  }
  codes_.create(descriptors.rows, descriptors.cols, CV_8U);
  ranges_.create(descriptors.rows, 2, CV_32F);
  for (int r = 0; r < descriptors.rows; ++r) {
    const float* values = descriptors.ptr<float>(r);
    const auto [low, high] = std::minmax_element(values, values + descriptors.cols);
    const float step = (*high - *low) / 255.f;
    const float inverse = step > 0 ? 1.f / step : 0.f;
    uchar* codes = codes_.ptr<uchar>(r);
    for (int c = 0; c < descriptors.cols; ++c) {
      codes[c] = cv::saturate_cast<uchar>((values[c] - *low) * inverse);
    }
    ranges_.at<float>(r, 0) = *low;
    ranges_.at<float>(r, 1) = step;
  }
}

void CompactDescriptors::DecodeRow(int row, cv::Mat out) const {
  if (precision_ == DescriptorPrecision::kHalf) {
    // A loop rather than convertTo(), whose set-up costs more than one row's 64 values.
    GLVL_CHECK(out.rows == 1 && out.cols == codes_.cols && out.type() == CV_32F);
    const cv::float16_t* halves = codes_.ptr<cv::float16_t>(row);
    float* values = out.ptr<float>();
    for (int c = 0; c < codes_.cols; ++c) values[c] = static_cast<float>(halves[c]);
    return;
  }
  const uchar* codes = codes_.ptr<uchar>(row);
  if (norm_ == DescriptorNorm::kHamming) {
    std::copy(codes, codes + codes_.cols, out.ptr<uchar>());
    return;
  }
  const float low = ranges_.at<float>(row, 0), step = ranges_.at<float>(row, 1);
  float* values = out.ptr<float>();
  for (int c = 0; c < codes_.cols; ++c) values[c] = low + step * codes[c];
}

CompactDescriptors::Query CompactDescriptors::Prepare(const float* query) const {
  GLVL_CHECK(norm_ == DescriptorNorm::kL2 && precision_ == DescriptorPrecision::kBytes);
  const int cols = codes_.cols;
  Query prepared;
  prepared.values.assign(cols, 0);
  float largest = 0;
  double sum = 0;
  for (int c = 0; c < cols; ++c) {
    largest = std::max(largest, std::abs(query[c]));
    sum += query[c];
  }
  prepared.sum = static_cast<float>(sum);
  if (largest == 0) return prepared;
  const double levels =
      std::min(32767.0, std::floor(2147483647.0 / (255.0 * std::max(cols, 1))));
  prepared.step = static_cast<float>(largest / levels);
  for (int c = 0; c < cols; ++c) {
    prepared.values[c] = static_cast<std::int16_t>(std::lround(query[c] / prepared.step));
  }
  return prepared;
}

float CompactDescriptors::Dot(int row, const Query& query) const {
  GLVL_CHECK(norm_ == DescriptorNorm::kL2 && precision_ == DescriptorPrecision::kBytes &&
             row >= 0 && row < codes_.rows &&
             static_cast<int>(query.values.size()) == codes_.cols);
  const uchar* codes = codes_.ptr<uchar>(row);
  const std::int16_t* values = query.values.data();
  // A plain integer sum, which the compiler vectorises (pmaddwd); Prepare() bounds it.
  std::int32_t dot = 0;
  for (int c = 0; c < codes_.cols; ++c) dot += static_cast<std::int16_t>(codes[c]) * values[c];
  return ranges_.at<float>(row, 0) * query.sum +
         ranges_.at<float>(row, 1) * (static_cast<float>(dot) * query.step);
}

cv::Mat CompactDescriptors::Decode() const {
  cv::Mat decoded(codes_.rows, codes_.cols, DescriptorType(norm_));
  if (precision_ == DescriptorPrecision::kHalf) {
    if (codes_.rows > 0) codes_.convertTo(decoded, CV_32F);  // all rows at once
    return decoded;
  }
  for (int r = 0; r < codes_.rows; ++r) DecodeRow(r, decoded.row(r));
  return decoded;
}

void CompactDescriptors::Append(const CompactDescriptors& more) {
  if (more.rows() == 0) return;
  if (rows() == 0) {
    norm_ = more.norm_;
    precision_ = more.precision_;
    codes_ = more.codes_.clone();  // a copy: push_back below must never write into `more`
    ranges_ = more.ranges_.clone();
    return;
  }
  GLVL_CHECK(more.cols() == cols() && more.norm_ == norm_ && more.precision_ == precision_);
  codes_.push_back(more.codes_);
  if (!ranges_.empty() || !more.ranges_.empty()) ranges_.push_back(more.ranges_);
}

void CompactDescriptors::Save(BinaryWriter* out) const {
  out->WriteMat(codes_);
  out->WriteMat(ranges_);
}

CompactDescriptors CompactDescriptors::Load(BinaryReader* in, DescriptorNorm norm,
                                            const std::string& where) {
  CompactDescriptors compact;
  compact.norm_ = norm;
  compact.codes_ = in->ReadMat();
  compact.ranges_ = in->ReadMat();
  const cv::Mat& codes = compact.codes_;
  const cv::Mat& ranges = compact.ranges_;
  const bool half = norm == DescriptorNorm::kL2 && codes.rows > 0 && codes.type() == CV_16F;
  if (half) compact.precision_ = DescriptorPrecision::kHalf;
  bool values_ok = codes.rows == 0 || codes.type() == CV_8U;
  if (half) {
    // Finite unless every exponent bit is set (infinity, NaN): checked on the bits, as each
    // fetch of a cell from the index file loads it.
    values_ok = true;
    for (int r = 0; r < codes.rows && values_ok; ++r) {
      const std::uint16_t* bits = codes.ptr<std::uint16_t>(r);
      for (int c = 0; c < codes.cols; ++c) values_ok &= (bits[c] & 0x7C00) != 0x7C00;
    }
  }
  const bool ranges_ok =
      norm == DescriptorNorm::kHamming || half
          ? ranges.empty()
          : codes.rows == 0 || (ranges.rows == codes.rows && ranges.cols == 2 &&
                                ranges.type() == CV_32F && cv::checkRange(ranges));
  GLVL_CHECK_IO(values_ok && ranges_ok,
                where << " is corrupt (" << codes.rows << " x " << codes.cols
                      << " descriptor codes of type " << cv::typeToString(codes.type())
                      << (values_ok ? "" : ", a half float not finite") << ", " << ranges.rows
                      << " x " << ranges.cols << " ranges for " << DescriptorNormName(norm)
                      << " descriptors)");
  if (codes.rows == 0) {
    compact.codes_ = cv::Mat(0, codes.cols, CV_8U);
    if (norm == DescriptorNorm::kL2) compact.ranges_ = cv::Mat(0, 2, CV_32F);
  }
  return compact;
}

}  // namespace glvl
