#include "libglvl/feature/compact_descriptors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("CompactDescriptors: float rows within half a step, binary rows exact", "[feature]") {
  cv::Mat floats(50, 128, CV_32F);
  cv::randu(floats, -0.3, 0.7);
  floats.row(7).setTo(0.25f);  // a constant row: step 0, decoded exactly
  const CompactDescriptors compact(floats, DescriptorNorm::kL2);
  CHECK(compact.rows() == 50);
  CHECK(compact.cols() == 128);
  CHECK(compact.bytes() == 50 * (128 + 2 * sizeof(float)));  // a quarter of 50 x 512, and more
  const cv::Mat decoded = compact.Decode();
  REQUIRE(decoded.type() == CV_32F);
  for (int r = 0; r < floats.rows; ++r) {
    double low, high;
    cv::minMaxLoc(floats.row(r), &low, &high);
    const double step = (high - low) / 255;
    CHECK(cv::norm(floats.row(r), decoded.row(r), cv::NORM_INF) <= step / 2 + 1e-6);
  }
  CHECK(cv::norm(decoded.row(7), cv::Mat(1, 128, CV_32F, cv::Scalar(0.25f)), cv::NORM_INF) == 0);
  // One row into a row of another matrix.
  cv::Mat row(1, 128, CV_32F);
  compact.DecodeRow(3, row);
  CHECK(cv::norm(row, decoded.row(3), cv::NORM_INF) == 0);

  cv::Mat bits(20, 32, CV_8U);
  cv::randu(bits, 0, 256);
  const CompactDescriptors binary(bits, DescriptorNorm::kHamming);
  CHECK(binary.bytes() == 20 * 32);
  CHECK(cv::norm(binary.Decode(), bits, cv::NORM_INF) == 0);

  GLVL_CHECK_THROWS(CompactDescriptors(bits, DescriptorNorm::kL2), std::invalid_argument,
                    "L2 descriptors must be of type 5, got 0");
}

// The rows' products with a query, as a region's index scores its reduced global descriptors:
// those of the decoded rows, within the query's rounding; and with the largest codes and query
// values, no overflow.
TEST_CASE("CompactDescriptors: a prepared query's products, as the decoded rows'", "[feature]") {
  cv::Mat rows(40, 1024, CV_32F), query(1, 1024, CV_32F);
  cv::randu(rows, -0.1, 0.1);
  cv::randn(query, 0, 0.03);
  const CompactDescriptors compact(rows, DescriptorNorm::kL2);
  const CompactDescriptors::Query prepared = compact.Prepare(query.ptr<float>());
  double largest = 0;
  cv::minMaxLoc(cv::abs(query), nullptr, &largest);
  CHECK(prepared.step == Approx(largest / 8224));  // 2^31 / (255 x 1,024) levels
  CHECK(prepared.sum == Approx(cv::sum(query)[0]));
  const cv::Mat decoded = compact.Decode();
  for (int r = 0; r < rows.rows; ++r) {
    const double want = decoded.row(r).dot(query);
    // Each query value within half a step; each decoded value at most 0.1 + its range's step.
    REQUIRE(compact.Dot(r, prepared) == Approx(want).margin(1024 * 0.11 * prepared.step / 2));
  }
  // Codes of 255 everywhere against the largest query values: 1,024 x 255 x 8,224 fits.
  cv::Mat high(1, 1024, CV_32F, cv::Scalar(1));
  high.at<float>(0) = 0;  // the row's range: codes 255 but for this one
  const cv::Mat ones(1, 1024, CV_32F, cv::Scalar(1));
  const CompactDescriptors top(high, DescriptorNorm::kL2);
  CHECK(top.Dot(0, top.Prepare(ones.ptr<float>())) == Approx(1023).epsilon(1e-5));
  // An all-zero query scores every row 0.
  const cv::Mat zeros = cv::Mat::zeros(1, 1024, CV_32F);
  CHECK(compact.Dot(5, compact.Prepare(zeros.ptr<float>())) == 0);
}

TEST_CASE("CompactDescriptors: save and load round trip exactly; damage is refused", "[feature]") {
  test::TempDir dir;
  cv::Mat floats(10, 64, CV_32F);
  cv::randn(floats, 0, 0.1);
  const CompactDescriptors compact(floats, DescriptorNorm::kL2);
  {
    BinaryWriter out(dir.File("c.bin"));
    compact.Save(&out);
    CompactDescriptors(cv::Mat(0, 64, CV_32F), DescriptorNorm::kL2).Save(&out);
    // Ranges of the wrong shape for 10 rows.
    out.WriteMat(cv::Mat(10, 64, CV_8U, cv::Scalar(1)));
    out.WriteMat(cv::Mat(9, 2, CV_32F, cv::Scalar(1)));
    out.Close();
  }
  BinaryReader in(dir.File("c.bin"));
  const CompactDescriptors loaded = CompactDescriptors::Load(&in, DescriptorNorm::kL2, "x");
  CHECK(cv::norm(loaded.Decode(), compact.Decode(), cv::NORM_INF) == 0);
  const CompactDescriptors none = CompactDescriptors::Load(&in, DescriptorNorm::kL2, "x");
  CHECK(none.rows() == 0);
  CHECK(none.Decode().type() == CV_32F);
  // Load() reads on, so it is called once (not through GLVL_CHECK_THROWS).
  try {
    CompactDescriptors::Load(&in, DescriptorNorm::kL2, "cell 4");
    FAIL("damaged ranges were accepted");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Catch::Contains("cell 4 is corrupt (10 x 64 descriptor codes of type "
                                         "CV_8UC1, 9 x 2 ranges for L2 descriptors)"));
  }
}

TEST_CASE("CompactDescriptors: half floats within 2^-11 of each value, saved exactly",
          "[feature]") {
  test::TempDir dir;
  cv::Mat floats(40, 64, CV_32F);
  cv::randn(floats, 0, 0.15);
  const CompactDescriptors half(floats, DescriptorNorm::kL2, DescriptorPrecision::kHalf);
  CHECK(half.precision() == DescriptorPrecision::kHalf);
  CHECK(half.bytes() == 40 * 64 * 2);
  const cv::Mat decoded = half.Decode();
  REQUIRE(decoded.type() == CV_32F);
  for (int r = 0; r < floats.rows; ++r) {
    for (int c = 0; c < floats.cols; ++c) {
      const float value = floats.at<float>(r, c);
      // Relative 2^-11 for normal halves; absolute 2^-25 below them (subnormal steps of 2^-24).
      CHECK(std::abs(decoded.at<float>(r, c) - value) <=
            std::max(std::abs(value) * std::ldexp(1.0f, -11), std::ldexp(1.0f, -25)));
    }
  }
  // Tighter than bytes on the same rows: XFeat's unit-length rows of 64 are the case.
  const cv::Mat bytes = CompactDescriptors(floats, DescriptorNorm::kL2).Decode();
  CHECK(cv::norm(decoded, floats, cv::NORM_L2) < cv::norm(bytes, floats, cv::NORM_L2) / 4);
  cv::Mat row(1, 64, CV_32F);
  half.DecodeRow(5, row);
  CHECK(cv::norm(row, decoded.row(5), cv::NORM_INF) == 0);
  // Appended to an empty store, and to itself.
  CompactDescriptors all;
  all.Append(half);
  all.Append(half);
  CHECK(all.rows() == 80);
  CHECK(cv::norm(all.Decode().rowRange(40, 80), decoded, cv::NORM_INF) == 0);
  {
    BinaryWriter out(dir.File("h.bin"));
    half.Save(&out);
    // A half-float code that is not finite.
    cv::Mat bad(2, 64, CV_16F, cv::Scalar(0));
    bad.at<cv::float16_t>(1, 3) = cv::float16_t(std::numeric_limits<float>::infinity());
    out.WriteMat(bad);
    out.WriteMat(cv::Mat());
    out.Close();
  }
  BinaryReader in(dir.File("h.bin"));
  const CompactDescriptors loaded = CompactDescriptors::Load(&in, DescriptorNorm::kL2, "x");
  CHECK(loaded.precision() == DescriptorPrecision::kHalf);
  CHECK(cv::norm(loaded.Decode(), decoded, cv::NORM_INF) == 0);
  try {
    CompactDescriptors::Load(&in, DescriptorNorm::kL2, "cell 9");
    FAIL("a non-finite half float was accepted");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Catch::Contains("cell 9 is corrupt (2 x 64 descriptor codes of type "
                                         "CV_16FC1, a half float not finite"));
  }
  // A value half floats cannot hold is refused when encoding, not saved as infinity.
  cv::Mat large = floats.clone();
  large.at<float>(2, 7) = 1e5f;
  GLVL_CHECK_THROWS(CompactDescriptors(large, DescriptorNorm::kL2, DescriptorPrecision::kHalf),
                    std::invalid_argument, "beyond +-65504, the range of half floats");
}

}  // namespace
}  // namespace glvl
