#include "libglvl/retrieval/descriptor_reduction.h"

#include <array>
#include <cmath>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

// 400 rows of 12 values: 1 everywhere, plus 10 or -10 along axis 0 or 1 or -1 along axis 1 (in
// turn), plus noise of 0.001: the principal axes are axis 0 (variance 50) and axis 1 (0.5).
cv::Mat TwoAxisSamples() {
  cv::RNG rng(1);
  cv::Mat rows(400, 12, CV_32F);
  for (int r = 0; r < 400; ++r) {
    for (int c = 0; c < 12; ++c) {
      rows.at<float>(r, c) = 1.f + static_cast<float>(rng.gaussian(0.001));
    }
    rows.at<float>(r, r % 4 < 2 ? 0 : 1) += std::array<float, 4>{10, -10, 1, -1}[r % 4];
  }
  return rows;
}

// 1 everywhere, plus `a` along axis 0 and `b` along axis 1.
cv::Mat Point(float a, float b) {
  cv::Mat row(1, 12, CV_32F, cv::Scalar(1));
  row.at<float>(0) += a;
  row.at<float>(1) += b;
  return row;
}

TEST_CASE("DescriptorReduction: leading components, whitened, L2-normalised rows",
          "[retrieval]") {
  const cv::Mat samples = TwoAxisSamples();
  const DescriptorReduction plain = DescriptorReduction::Fit(samples, 2, false);
  const DescriptorReduction white = DescriptorReduction::Fit(samples, 2, true);
  CHECK(plain.input_dims() == 12);
  CHECK(plain.output_dims() == 2);
  // (30, 2) from the mean: unwhitened its direction, whitened (30 / sqrt(50), 2 / sqrt(0.5)),
  // each normalised; a component's sign is PCA's choice.
  const cv::Mat p = cv::abs(plain.Apply(Point(30, 2))), w = cv::abs(white.Apply(Point(30, 2)));
  REQUIRE(p.size() == cv::Size(2, 1));
  CHECK(p.at<float>(0) == Approx(30 / std::hypot(30, 2)).margin(1e-3));
  CHECK(p.at<float>(1) == Approx(2 / std::hypot(30, 2)).margin(1e-3));
  const double a = 30 / std::sqrt(50), b = 2 / std::sqrt(0.5);
  CHECK(w.at<float>(0) == Approx(a / std::hypot(a, b)).margin(1e-3));
  CHECK(w.at<float>(1) == Approx(b / std::hypot(a, b)).margin(1e-3));
  // Every row comes back normalised; the noise is gone.
  const cv::Mat all = white.Apply(samples);
  for (int r = 0; r < all.rows; ++r) REQUIRE(cv::norm(all.row(r)) == Approx(1).epsilon(1e-5));
  CHECK(std::abs(plain.Apply(Point(0, -1)).at<float>(0)) < 1e-3);
  // A zero row (no features) stays zero, not the mean's opposite.
  CHECK(cv::countNonZero(white.Apply(cv::Mat::zeros(1, 12, CV_32F))) == 0);
}

// Fewer samples than values, as a region's 4,096 VLAD descriptors of 8,192: the components
// come from the samples' own Gram matrix. They are cv::PCA's (a component's sign aside), and so
// are the reduced rows: whitened by cv::PCA's variances, each normalised, up to the sign per
// component.
TEST_CASE("DescriptorReduction: fewer samples than values, as cv::PCA", "[retrieval]") {
  cv::RNG rng(7);
  cv::Mat basis(6, 200, CV_32F), weights(60, 6, CV_32F), noise(60, 200, CV_32F);
  rng.fill(basis, cv::RNG::NORMAL, 0, 1);
  rng.fill(weights, cv::RNG::NORMAL, 0, 1);
  rng.fill(noise, cv::RNG::NORMAL, 0, 0.01);
  // Six directions of distinct spread (8, 4, 2, 1, 0.5, 0.25) over a little noise.
  for (int c = 0; c < 6; ++c) weights.col(c) *= 8.0 / (1 << c);
  const cv::Mat samples = weights * basis + noise;
  REQUIRE(samples.rows < samples.cols);
  const cv::PCA pca(samples, cv::noArray(), cv::PCA::DATA_AS_ROW, 4);
  const DescriptorReduction white = DescriptorReduction::Fit(samples, 4, true);
  REQUIRE(white.output_dims() == 4);
  cv::Mat expected = pca.project(samples);
  for (int c = 0; c < 4; ++c) expected.col(c) /= std::sqrt(pca.eigenvalues.at<float>(c));
  const cv::Mat reduced = white.Apply(samples);
  for (int r = 0; r < samples.rows; ++r) {
    const cv::Mat want = expected.row(r) / cv::norm(expected.row(r));
    for (int c = 0; c < 4; ++c) {
      REQUIRE(std::abs(reduced.at<float>(r, c)) ==
              Approx(std::abs(want.at<float>(c))).margin(1e-3));
    }
  }
}

TEST_CASE("DescriptorReduction: none, save and load, and bad input", "[retrieval]") {
  const DescriptorReduction none;
  const cv::Mat row = Point(3, 1);
  CHECK(none.empty());
  CHECK(none.Apply(row).data == row.data);  // itself
  test::TempDir dir;
  const DescriptorReduction fitted = DescriptorReduction::Fit(TwoAxisSamples(), 3, true);
  for (const DescriptorReduction* reduction : {&none, &fitted}) {
    {
      BinaryWriter out(dir.File("r.bin"));
      reduction->Save(&out);
      out.Close();
    }
    BinaryReader in(dir.File("r.bin"));
    const DescriptorReduction loaded = DescriptorReduction::Load(&in, "r.bin");
    REQUIRE(loaded.empty() == reduction->empty());
    if (!loaded.empty()) CHECK(cv::norm(loaded.Apply(row), fitted.Apply(row), cv::NORM_INF) == 0);
  }
  GLVL_CHECK_THROWS(DescriptorReduction::Fit(TwoAxisSamples().rowRange(0, 3), 3, true),
                    std::invalid_argument,
                    "DescriptorReduction: 3 dimensions cannot be learned from 3 descriptors of "
                    "12 values");
  GLVL_CHECK_THROWS(fitted.Apply(cv::Mat::zeros(1, 5, CV_32F)), std::invalid_argument,
                    "DescriptorReduction: descriptors of 5 values, it reduces 12");
  {  // a projection as wide as its input reduces nothing: corrupt
    BinaryWriter out(dir.File("bad.bin"));
    out.WriteMat(cv::Mat::zeros(1, 4, CV_32F));
    out.WriteMat(cv::Mat::zeros(4, 4, CV_32F));
    out.Close();
  }
  const auto load = [&] {
    BinaryReader in(dir.File("bad.bin"));
    return DescriptorReduction::Load(&in, "bad.bin");
  };
  GLVL_CHECK_THROWS(load(), std::runtime_error,
                    "bad.bin: its descriptor reduction is corrupt (a 4 x 4 projection, a 1 x 4 "
                    "mean)");
}

}  // namespace
}  // namespace glvl
