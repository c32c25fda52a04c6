// PatchIndex's build: detection on threads, in shards, past its memory bound, its estimate and
// its limits (patch_index_test.cc: what a built index holds, saves and refuses).
#include "libglvl/retrieval/patch_index.h"

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/retrieval/patch_index_fixture.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("PatchIndex: cells detected, patches described on one thread or two: one index",
          "[retrieval]") {
  IndexFixture f;
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const PatchIndex one =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  cv::setNumThreads(2);
  std::vector<std::pair<std::size_t, std::size_t>> calls;
  const PatchIndex two = PatchIndex::Build(
      f.map, f.options, *f.detector, f.retriever.get(), f.Signature(),
      [&](std::size_t done, std::size_t total) { calls.emplace_back(done, total); });
  cv::setNumThreads(threads);
  // Two stages, each counted in order from 1 (from whichever thread): the 12 cells, then the 35
  // patches.
  REQUIRE(calls.size() == 12 + 35);
  for (std::size_t k = 0; k < calls.size(); ++k) {
    const bool cells = k < 12;
    CHECK(calls[k] == std::make_pair(cells ? k + 1 : k - 11, std::size_t{cells ? 12u : 35u}));
  }
  for (int i = 0; i < 35; ++i) {
    const Features a = one.PatchFeatures(i), b = two.PatchFeatures(i);
    REQUIRE(a.size() == b.size());
    CHECK(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF) == 0);
    CHECK(cv::norm(one.descriptors().Ranked(i), two.descriptors().Ranked(i), cv::NORM_INF) == 0);
  }
}

// `a` and `b` are the same index: each patch's features and descriptor exactly, and their saved
// files alike but for the build's seconds (one double).
void RequireSameIndex(const PatchIndex& a, const GlobalDescriptor& a_retriever,
                      const PatchIndex& b, const GlobalDescriptor& b_retriever,
                      const test::TempDir& dir) {
  REQUIRE(a.entries().size() == b.entries().size());
  for (int i = 0; i < static_cast<int>(a.entries().size()); ++i) {
    const Features fa = a.PatchFeatures(i), fb = b.PatchFeatures(i);
    REQUIRE(fa.size() == fb.size());
    for (std::size_t k = 0; k < fa.size(); ++k) REQUIRE(fa.keypoints[k].pt == fb.keypoints[k].pt);
    REQUIRE(cv::norm(fa.descriptors, fb.descriptors, cv::NORM_INF) == 0);
    REQUIRE(cv::norm(a.descriptors().Ranked(i), b.descriptors().Ranked(i), cv::NORM_INF) == 0);
  }
  a.Save(dir.File("a.idx"), a_retriever);
  b.Save(dir.File("b.idx"), b_retriever);
  const std::string bytes_a = test::ReadText(dir.File("a.idx"));
  const std::string bytes_b = test::ReadText(dir.File("b.idx"));
  REQUIRE(bytes_a.size() == bytes_b.size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < bytes_a.size(); ++k) differing += bytes_a[k] != bytes_b[k];
  CHECK(differing <= 8);
}

TEST_CASE("PatchIndex: shards built apart and merged give the index Build() gives",
          "[retrieval]") {
  IndexFixture f;
  Config orb = Config::Parse("{name: orb, max_features: 200}");
  const std::unique_ptr<Detector> orb_detector = DetectorRegistry().Create(orb);
  // SIFT's 12 grid cells in 3 shards (4 each), ORB's 35 patch cells in 2 (17 and 18).
  for (const auto& [detector, count] :
       {std::pair<const Detector*, int>{f.detector.get(), 3}, {orb_detector.get(), 2}}) {
    auto built_retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
    const PatchIndex built =
        PatchIndex::Build(f.map, f.options, *detector, built_retriever.get(), f.Signature());
    std::vector<std::string> shards;
    for (int shard = count - 1; shard >= 0; --shard) {  // in any order
      shards.push_back(f.dir.File("shard-" + std::to_string(shard)));
      PatchIndex::BuildShard(f.map, f.options, *detector, f.Signature(), shard, count,
                             shards.back());
    }
    auto merged_retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
    const PatchIndex merged = PatchIndex::Merge(f.map, f.options, *detector,
                                                merged_retriever.get(), f.Signature(), shards);
    RequireSameIndex(built, *built_retriever, merged, *merged_retriever, f.dir);
  }
  // Shards missing, given twice, or of another configuration.
  std::vector<std::string> shards;
  for (int shard = 0; shard < 2; ++shard) {
    shards.push_back(f.dir.File("two-" + std::to_string(shard)));
    PatchIndex::BuildShard(f.map, f.options, *f.detector, f.Signature(), shard, 2, shards.back());
  }
  GLVL_CHECK_THROWS(PatchIndex::Merge(f.map, f.options, *f.detector, f.retriever.get(),
                                      f.Signature(), {shards[1]}),
                    std::runtime_error, "two-1' is shard 1 of 2, but 1 shard files were given");
  GLVL_CHECK_THROWS(PatchIndex::Merge(f.map, f.options, *f.detector, f.retriever.get(),
                                      f.Signature(), {shards[1], shards[1]}),
                    std::invalid_argument, "two-1' are both shard 1");
  IndexOptions other = f.options;
  other.tiling.stride = 40;
  const std::string other_signature = PatchIndex::Signature(
      f.map, other, f.detector_block.ToYaml(), f.retriever_block.ToYaml());
  GLVL_CHECK_THROWS(PatchIndex::Merge(f.map, other, *f.detector, f.retriever.get(),
                                      other_signature, shards),
                    std::invalid_argument,
                    "two-0' was built for another map or configuration: the index has 'tiling: "
                    "100 50 m', this run 'tiling: 100 40 m'");
  GLVL_CHECK_THROWS(PatchIndex::BuildShard(f.map, f.options, *f.detector, f.Signature(), 2, 2,
                                           f.dir.File("x")),
                    std::invalid_argument, "shard 2 of 2: must be 0 .. count - 1");
}

TEST_CASE("PatchIndex: a build past its memory bound spills features to a file, same index",
          "[retrieval]") {
  IndexFixture f;
  const PatchIndex held =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  CHECK_FALSE(held.cells().spilled());
  IndexOptions bounded = f.options;
  bounded.build_memory_mb = 0;  // every cell with features spilled
  const auto glvl_cells = [] {
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(
             std::filesystem::temp_directory_path())) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("glvl_cells_", 0) == 0) {
        files.push_back(name);
      }
    }
    return files;
  };
  {
    auto retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
    const PatchIndex spilled =
        PatchIndex::Build(f.map, bounded, *f.detector, retriever.get(), f.Signature());
    CHECK(spilled.cells().spilled());
    CHECK(spilled.cells().bytes() == 0);
    CHECK(glvl_cells().empty());  // unlinked as soon as it was open
    // Saved, it writes its features from the file.
    RequireSameIndex(held, *f.retriever, spilled, *retriever, f.dir);
  }
}

TEST_CASE("PatchIndex: a map of more patches than index.max_patches is refused up front",
          "[retrieval]") {
  IndexFixture f;
  f.options.max_patches = 34;  // the map gives 35
  GLVL_CHECK_THROWS(
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature()),
      std::invalid_argument,
      "(800 x 600 px at 0.5 m/px) would be cut into 35 patches of 100 m every 50 m, more than "
      "index.max_patches = 34: raise it (0: no limit)");
  f.options.max_patches = 0;  // no limit
  CHECK(PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature())
            .entries()
            .size() == 35);
  Config negative = Config::Parse("max_patches: -1\n", "run.yaml");
  GLVL_CHECK_THROWS(IndexOptions::FromConfig(negative), std::invalid_argument,
                    "IndexOptions.max_patches = -1, must be >= 0");
}

TEST_CASE("PatchIndex::Estimate: from every cell, the features' bytes of the build exactly",
          "[retrieval]") {
  IndexFixture f;
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  double bytes = 0;
  for (std::size_t i = 0; i < index.cells().size(); ++i) {
    const FeatureCells::Cell& cell = index.cells().cell(i);
    // 6 floats a keypoint; 128 bytes and two floats a compact SIFT descriptor.
    bytes += cell.keypoints.size() * 24.0 + cell.descriptors.rows() * (128.0 + 8.0);
  }
  const IndexEstimate all = PatchIndex::Estimate(f.map, f.options, *f.detector, 100);
  CHECK(all.patches == 35);
  CHECK(all.cells == 12);
  CHECK(all.with_data == 12);
  CHECK(all.sampled == 12);  // no more than there are
  CHECK(all.bytes == Approx(bytes));
  CHECK(all.seconds > 0);
  CHECK(all.describe_seconds == 0);  // no retriever given
  // Given one (a fresh one: it learns from the sample), the patches' description too; one whose
  // vocabulary the sample cannot train leaves it out.
  Config block = Config::Parse("{name: vlad, words: 16}");
  const auto vlad = GlobalDescriptorRegistry().Create(block);
  CHECK(PatchIndex::Estimate(f.map, f.options, *f.detector, 100, vlad.get()).describe_seconds > 0);
  Config big = Config::Parse("{name: vlad, words: 50000, training_samples: 50000}");
  const auto untrainable = GlobalDescriptorRegistry().Create(big);
  const IndexEstimate untrained =
      PatchIndex::Estimate(f.map, f.options, *f.detector, 3, untrainable.get());
  CHECK(untrained.describe_seconds == 0);
  CHECK(untrained.sampled == 3);
  const IndexEstimate few = PatchIndex::Estimate(f.map, f.options, *f.detector, 3);
  CHECK(few.sampled == 3);
  CHECK(few.bytes == Approx(bytes).epsilon(0.3));  // the map's texture is uniform
  CHECK(PatchIndex::Estimate(f.map, f.options, *f.detector, 0).sampled == 0);
  // The fine level's options: 0.5 m/px read at 0.25 m/px; none when min_resolution_m (0.5)
  // would make it the main level again.
  f.options.fine_upsample = 2;
  CHECK(f.options.Levels(f.map).size() == 1);
  f.options.min_resolution_m = 0.25;
  const std::vector<IndexOptions> levels = f.options.Levels(f.map);
  REQUIRE(levels.size() == 2);
  CHECK(levels[1].upsample == 2);
  CHECK(levels[1].fine_upsample == 0);
  CHECK(levels[0].upsample == 1);
}

// SIFT, but said to normalise its image as a whole (as XFeat does): the index keeps one cell per
// patch.
class WholeImageSift : public Detector {
 public:
  WholeImageSift() {
    Config block = Config::Parse("{name: sift, max_features: 600}");
    sift_ = DetectorRegistry().Create(block);
  }
  Features Detect(const cv::Mat& image, const cv::Mat& mask) const override {
    return sift_->Detect(image, mask);
  }
  DescriptorNorm Norm() const override { return sift_->Norm(); }
  std::string Name() const override { return "whole-image sift"; }
  int ContextPx() const override { return 0; }

 private:
  std::unique_ptr<Detector> sift_;
};

TEST_CASE("PatchIndex: a detector without local support is run on each patch on its own",
          "[retrieval]") {
  IndexFixture f;
  const WholeImageSift detector;
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, detector, f.retriever.get(), f.Signature());
  REQUIRE(index.cells().layout() == FeatureCells::Layout::kPatches);
  REQUIRE(index.cells().size() == 35);
  for (int i : {0, 8, 34}) {
    const cv::Rect& window = index.entries()[i].patch.window;
    CHECK(index.cells().Window(i) == window);
    // The features of the patch read alone, as the index reads it, exactly (the descriptors
    // within CompactDescriptors' half step).
    const MapPatch pixels = f.map.Read(window, index.geometry().ReadSize(window));
    cv::Mat mask;
    cv::erode(pixels.mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
    Features alone = detector.Detect(pixels.Gray(), mask);
    index.geometry().ToMapPixels(window, &alone.keypoints);
    const Features features = index.PatchFeatures(i);
    REQUIRE(features.size() == alone.size());
    for (std::size_t k = 0; k < features.size(); ++k) {
      REQUIRE(features.keypoints[k].pt == alone.keypoints[k].pt);
    }
    CHECK(cv::norm(features.descriptors, alone.descriptors, cv::NORM_INF) < 0.01);
  }
  // Saved and loaded with its layout.
  const std::string path = f.dir.File("patches.idx");
  index.Save(path, *f.retriever);
  auto retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
  const PatchIndex loaded =
      PatchIndex::Load(path, f.map, f.options, retriever.get(), f.Signature());
  REQUIRE(loaded.cells().layout() == FeatureCells::Layout::kPatches);
  CHECK(cv::norm(loaded.PatchFeatures(8).descriptors, index.PatchFeatures(8).descriptors,
                 cv::NORM_INF) == 0);
  // The estimate samples patches: all 35, the bytes of the build exactly.
  double bytes = 0;
  for (std::size_t i = 0; i < index.cells().size(); ++i) {
    const FeatureCells::Cell& cell = index.cells().cell(i);
    bytes += cell.keypoints.size() * 24.0 + cell.descriptors.bytes();
  }
  const IndexEstimate estimate = PatchIndex::Estimate(f.map, f.options, detector, 100);
  CHECK(estimate.cells == 35);
  CHECK(estimate.bytes == Approx(bytes));
}

}  // namespace
}  // namespace glvl
