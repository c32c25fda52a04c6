#include "libglvl/retrieval/vlad.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/testing/detector_conformance.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

std::unique_ptr<Detector> Sift() {
  RegisterBuiltinPlugins();
  Config block = Config::Parse("{name: sift, max_features: 800}");
  return DetectorRegistry().Create(block);
}

TEST_CASE("VLAD: normalised, deterministic, and rotation invariant", "[retrieval]") {
  auto sift = Sift();
  std::vector<Features> training;
  std::vector<cv::Mat> images;
  for (int i = 0; i < 6; ++i) {
    images.push_back(MakeShapesImage({320, 320}, 100 + i));
    training.push_back(sift->Detect(images.back()));
  }
  Config block = Config::Parse("{name: vlad, words: 16}");
  auto vlad = GlobalDescriptorRegistry().Create(block);
  vlad->Train(training, 5);
  const cv::Mat a = vlad->Describe(images[0], training[0]);
  CHECK(a.rows == 1);
  CHECK(a.cols == 16 * 128);
  CHECK(cv::norm(a) == Approx(1.0).epsilon(1e-5));
  // Same seed, same vocabulary.
  Config again_block = Config::Parse("{name: vlad, words: 16}");
  auto again = GlobalDescriptorRegistry().Create(again_block);
  again->Train(training, 5);
  CHECK(cv::norm(a, again->Describe(images[0], training[0]), cv::NORM_INF) == 0);
  // The same place rotated by 90 degrees is closer than any other place.
  cv::Mat rotated;
  cv::rotate(images[0], rotated, cv::ROTATE_90_CLOCKWISE);
  const double same = a.dot(vlad->Describe(rotated, sift->Detect(rotated)));
  for (int i = 1; i < 6; ++i) {
    CHECK(same > a.dot(vlad->Describe(images[i], training[i])) + 0.1);
  }
}

TEST_CASE("VLAD: options are checked and training needs enough features", "[retrieval]") {
  RegisterBuiltinPlugins();
  Config bad = Config::Parse("retriever: {name: vlad, words: 1}", "run.yaml");
  Config block = bad.Block("retriever");
  GLVL_CHECK_THROWS(GlobalDescriptorRegistry().Create(block), std::invalid_argument,
                    "run.yaml: retriever: VladOptions.words = 1, must be >= 2");
  Config ok = Config::Parse("{name: vlad, words: 64}");
  auto vlad = GlobalDescriptorRegistry().Create(ok);
  GLVL_CHECK_THROWS(vlad->Train({Features{}}, 0), std::invalid_argument, "fewer than 64 words");
  GLVL_CHECK_THROWS(vlad->Describe({}, Features{}), std::invalid_argument, "before the vocabulary");
}

}  // namespace
}  // namespace glvl
