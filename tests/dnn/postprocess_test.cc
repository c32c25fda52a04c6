#include <cmath>

#include "plugins/dnn/dnn_postprocess.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

cv::Mat Map(int channels, int rows, int cols, float value = 0) {
  const int dims[3] = {channels, rows, cols};
  return cv::Mat(3, dims, CV_32F, cv::Scalar(value));
}

float& At(cv::Mat& map, int c, int r, int q) { return map.ptr<float>(c)[r * map.size[2] + q]; }

TEST_CASE("Dnn post-processing: softmax and depth-to-space put each logit in its pixel", "[dnn]") {
  // 2 x 3 cells of 8 x 8; in cell (1, 2) position 8 * 5 + 3 is strong, elsewhere the dustbin.
  cv::Mat semi = Map(65, 2, 3);
  for (int r = 0; r < 2; ++r) {
    for (int q = 0; q < 3; ++q) At(semi, 64, r, q) = 10;
  }
  At(semi, 64, 1, 2) = 0;
  At(semi, 8 * 5 + 3, 1, 2) = 10;
  const cv::Mat probability = KeypointProbability(semi, 8, cv::Size(22, 14));
  REQUIRE(probability.size() == cv::Size(22, 14));  // cropped to the image
  cv::Point best;
  double top = 0;
  cv::minMaxLoc(probability, nullptr, &top, nullptr, &best);
  CHECK(best == cv::Point(2 * 8 + 3, 1 * 8 + 5));
  const double expected = std::exp(10.0) / (std::exp(10.0) + 64);
  CHECK(top == Approx(expected).epsilon(1e-5));
  // The other pixels of every cell share what the dustbin leaves.
  CHECK(probability.at<float>(0, 0) == Approx(1 / (std::exp(10.0) + 64)).epsilon(1e-5));
}

TEST_CASE("Dnn post-processing: sampling at cell centres returns the cell's values", "[dnn]") {
  cv::Mat map = Map(2, 4, 5);
  for (int r = 0; r < 4; ++r) {
    for (int q = 0; q < 5; ++q) {
      At(map, 0, r, q) = static_cast<float>(r * 10 + q);
      At(map, 1, r, q) = 1;
    }
  }
  const DnnSampling sampling = GENERATE(DnnSampling::kBilinear, DnnSampling::kBicubic);
  // Pixel (8 q + 3.5, 8 r + 3.5) is the centre of cell (r, q).
  const cv::Mat at_centres = SampleMap(map, {{8 * 2 + 3.5f, 8 * 1 + 3.5f}}, 8, sampling);
  CHECK(at_centres.at<float>(0, 0) == Approx(12));
  CHECK(at_centres.at<float>(0, 1) == Approx(1));
  // Half way between two cells in x, inside the map: linear data is reproduced by both.
  const cv::Mat between = SampleMap(map, {{8 * 2 + 7.5f, 8 * 1 + 3.5f}}, 8, sampling);
  CHECK(between.at<float>(0, 0) == Approx(12.5));
  // Outside the map counts as zero (PyTorch's zero padding): at the image corner, half way
  // between the corner cell and the padding in both axes, a quarter of the corner cell.
  if (sampling == DnnSampling::kBilinear) {
    const cv::Mat corner = SampleMap(map, {{-0.5f, -0.5f}}, 8, sampling);
    CHECK(corner.at<float>(0, 1) == Approx(0.25));
  }
}

TEST_CASE("Dnn post-processing: GeM is the mean at p = 1 and tends to the max", "[dnn]") {
  cv::Mat map = Map(2, 2, 2);
  const float first[4] = {1, 2, 3, 6}, second[4] = {4, 4, 4, 4};
  for (int i = 0; i < 4; ++i) {
    map.ptr<float>(0)[i] = first[i];
    map.ptr<float>(1)[i] = second[i];
  }
  const cv::Mat mean = GemDescriptor(map, 1);
  CHECK(mean.at<float>(0) / mean.at<float>(1) == Approx(3.0 / 4));
  CHECK(cv::norm(mean) == Approx(1));
  const cv::Mat max = GemDescriptor(map, 20);
  CHECK(max.at<float>(0) / max.at<float>(1) ==
        Approx(6 * std::pow(0.25, 1 / 20.0) / 4).epsilon(1e-4));
  // Negative values are clamped to (almost) zero.
  map.ptr<float>(0)[3] = -100;
  CHECK(GemDescriptor(map, 1).at<float>(0) / GemDescriptor(map, 1).at<float>(1) ==
        Approx(1.5 / 4).epsilon(1e-4));
}

}  // namespace
}  // namespace glvl
