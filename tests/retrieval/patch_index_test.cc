#include "libglvl/retrieval/patch_index.h"

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/retrieval/patch_index_fixture.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("PatchIndex: patches, features in map pixels and self-retrieval", "[retrieval]") {
  IndexFixture f;
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  // 800 x 600 px at 0.5 m/px, 200 px patches every 100 px: 7 x 5.
  REQUIRE(index.entries().size() == 35);
  CHECK(index.resolution_m() == Approx(0.5));
  for (std::size_t i = 0; i < index.entries().size(); ++i) {
    const PatchIndex::Entry& entry = index.entries()[i];
    CHECK_FALSE(entry.empty);
    const Features features = index.PatchFeatures(static_cast<int>(i));
    CHECK(features.size() > 30);
    CHECK(features.extent == WindowExtent(entry.patch.window));
    for (std::size_t k = 0; k < features.size(); ++k) {
      REQUIRE(entry.patch.Contains(features.keypoints[k].pt));
      if (k > 0) REQUIRE_FALSE(StrongerKeypoint(features.keypoints[k], features.keypoints[k - 1]));
    }
    CHECK(cv::norm(index.descriptors().Ranked(i)) == Approx(1.0).epsilon(1e-5));
  }
  // SIFT's features are local: 200 px cells, 4 x 3, each feature stored once, in the cell its
  // pixel lies in.
  REQUIRE(index.cells().layout() == FeatureCells::Layout::kGrid);
  REQUIRE(index.cells().size() == 12);
  CHECK(index.cells().Window(1) == cv::Rect(200, 0, 200, 200));
  // Each patch's own descriptor retrieves it first.
  int self_first = 0;
  for (std::size_t i = 0; i < index.entries().size(); ++i) {
    const std::vector<Candidate> top = index.TopK(index.descriptors().Ranked(i), 3);
    REQUIRE(top.size() == 3);
    CHECK(top[0].score >= top[1].score);
    self_first += top[0].patch == static_cast<int>(i);
  }
  CHECK(self_first == 35);
  // An empty descriptor (exhaustive retrieval) returns every patch in order.
  const std::vector<Candidate> all = index.TopK(cv::Mat(), 3);
  REQUIRE(all.size() == 35);
  CHECK(all[7].patch == 7);
}

// A retriever that records what Describe() is given: its descriptor is (1, image pixels).
class RecordingRetriever : public GlobalDescriptor {
 public:
  RecordingRetriever(bool trains, bool pixels) : trains_(trains), pixels_(pixels) {}
  std::string Name() const override { return "recording"; }
  bool NeedsTraining() const override { return trains_; }
  bool DescribesPixels() const override { return pixels_; }
  void Train(const std::vector<Features>& patches, int) override { trained_on = patches.size(); }
  cv::Mat Describe(const cv::Mat& image, const Features&) const override {
    ++described;
    return (cv::Mat_<float>(1, 2) << 1.f, static_cast<float>(image.total()));
  }
  std::size_t trained_on = 0;
  mutable int described = 0;

 private:
  bool trains_, pixels_;
};

TEST_CASE("PatchIndex: the build gives Describe() the patch's pixels only when it reads them",
          "[retrieval]") {
  IndexFixture f;
  for (const auto& [trains, pixels] : {std::pair{false, true}, {true, true}, {true, false}}) {
    RecordingRetriever retriever(trains, pixels);
    const PatchIndex index = PatchIndex::Build(f.map, f.options, *f.detector, &retriever, "x");
    CHECK(retriever.trained_on == (trains ? 12u : 0u));  // the 12 feature cells
    CHECK(retriever.described == 35);
    // 200 x 200 px patches at the index resolution (0.5 m/px): 40000 pixels, or none at all.
    for (std::size_t i = 0; i < index.entries().size(); ++i) {
      // Kept normalised: (1, 40000) / 40000 or (1, 0).
      CHECK(index.descriptors().Ranked(i).at<float>(1) == Approx(pixels ? 1.f : 0.f).margin(1e-4));
    }
  }
}

// Describes a patch by its pixels shrunk to 8 x 8 (64 values, mean removed, L2-normalised).
class ThumbnailRetriever : public GlobalDescriptor {
 public:
  std::string Name() const override { return "thumbnail"; }
  cv::Mat Describe(const cv::Mat& image, const Features&) const override {
    cv::Mat small;
    cv::resize(image, small, {8, 8}, 0, 0, cv::INTER_AREA);
    small.convertTo(small, CV_32F);
    small = small.reshape(1, 1) - cv::mean(small)[0];
    return small / std::max(cv::norm(small), 1e-9);
  }
};

TEST_CASE("PatchIndex: a region's global descriptors are reduced and ranked as reduced",
          "[retrieval]") {
  IndexFixture f;
  // 20 m patches every 10 m: 39 x 29 = 1131 of them, more than the 1024 learned from.
  f.options.tiling = {20, 10, TileUnit::kMeters};
  f.options.descriptor_dims = 16;
  f.options.reduction_samples = 1024;
  const ThumbnailRetriever retriever;
  Config orb = Config::Parse("{name: orb, max_features: 50}");
  const std::unique_ptr<Detector> orb_detector = DetectorRegistry().Create(orb);
  // SIFT's grid cells describe the patches after the detection, ORB's cell per patch as each is
  // read: the reduction is learned before the one and after the other, and is the same.
  std::vector<PatchIndex> indexes;
  for (const Detector* detector : {f.detector.get(), orb_detector.get()}) {
    ThumbnailRetriever own;
    indexes.push_back(PatchIndex::Build(f.map, f.options, *detector, &own, "thumbnails"));
  }
  const PatchIndex& index = indexes[0];
  REQUIRE(index.entries().size() == 1131);
  const PatchDescriptors& descriptors = index.descriptors();
  REQUIRE_FALSE(descriptors.reduction().empty());
  CHECK(descriptors.dims() == 64);
  CHECK(descriptors.reduction().input_dims() == 64);
  CHECK(descriptors.reduction().output_dims() == 16);
  int self_first = 0, exact_top = 0, flats = 0;
  std::vector<char> allowed(index.entries().size(), 0);
  for (int i = 0; i < 1131; i += 10) allowed[i] = 1;
  const auto whole_score = [&](int patch, const cv::Mat& query) {
    return descriptors.Whole(patch).dot(query);
  };
  for (int i = 0; i < 1131; ++i) {
    const PatchIndex::Entry& entry = index.entries()[i];
    const cv::Mat ranked = descriptors.Ranked(i);
    REQUIRE(ranked.cols == 16);
    // The reduction of its whole descriptor, kept compact: within 1/510 of the row's range (at
    // most 2 for unit rows). Zero for a patch whose thumbnail is flat (a zero row stays zero).
    const cv::Mat exact = descriptors.reduction().Apply(descriptors.Whole(i));
    REQUIRE(cv::norm(ranked, exact, cv::NORM_INF) <= 2.0 / 510 + 1e-6);
    const bool flat = cv::countNonZero(descriptors.Whole(i)) == 0;
    REQUIRE(cv::norm(exact) == Approx(flat ? 0 : 1).margin(1e-5));
    if (flat) REQUIRE(cv::norm(ranked) == 0);
    flats += flat;
    // The same reduction learned either way (codes may differ by a step where a value falls on
    // a rounding boundary).
    REQUIRE(cv::norm(ranked, indexes[1].descriptors().Ranked(i), cv::NORM_INF) <= 2.0 / 255);
    // A frame's descriptor, as the retriever gives it: its shortlist by the reduced descriptors,
    // ranked by the whole ones.
    const cv::Rect& window = entry.patch.window;
    const cv::Mat raw =
        retriever.Describe(f.map.Read(window, index.geometry().ReadSize(window)).Gray(), {});
    const std::vector<Candidate> top = index.TopK(raw, 5);
    REQUIRE(top.size() == 5);
    for (int k = 0; k < 5; ++k) REQUIRE(top[k].score == Approx(whole_score(top[k].patch, raw)));
    self_first += top[0].patch == i;
    // A patch's own reduced descriptor ranks by the reduced ones alone.
    // The compact rows are scored without decoding them, as decoded but for the query's
    // rounding (CompactDescriptors::Prepare).
    const std::vector<Candidate> reduced = index.TopK(ranked, 5);
    REQUIRE(reduced.size() == 5);
    for (const Candidate& c : reduced) {
      REQUIRE(c.score == Approx(descriptors.Ranked(c.patch).dot(ranked)).margin(1e-4));
    }
    if (i % 50 == 0) {
      // The shortlist misses nothing: the best by the whole descriptors over every patch.
      int best = 0;
      for (int p = 1; p < 1131; ++p) {
        if (whole_score(p, raw) > whole_score(best, raw)) best = p;
      }
      exact_top += top[0].patch == best;
      // With a prior, the allowed patches alone: the first 100 by their whole descriptors.
      const std::vector<Candidate> prior = index.TopK(raw, 0, allowed);
      REQUIRE(prior.size() == 114);
      for (std::size_t c = 0; c < prior.size(); ++c) {
        REQUIRE(allowed[prior[c].patch]);
        if (c < 100) REQUIRE(prior[c].score == Approx(whole_score(prior[c].patch, raw)));
        if (c > 0 && c != 100) REQUIRE(prior[c].score <= prior[c - 1].score);
      }
    }
  }
  CHECK(flats < 20);
  CHECK(self_first >= 1100);
  CHECK(exact_top == 23);  // of 23
  GLVL_CHECK_THROWS(index.TopK(cv::Mat::zeros(1, 32, CV_32F), 5), std::invalid_argument,
                    "global descriptor of 32 values, the index has 64 (reduced to 16)");
  // Saved and loaded with its reduction; the whole descriptors are read from the file.
  index.Save(f.dir.File("reduced.idx"), retriever);
  ThumbnailRetriever loaded_retriever;
  const PatchIndex loaded = PatchIndex::Load(f.dir.File("reduced.idx"), f.map, f.options,
                                             &loaded_retriever, "thumbnails");
  CHECK(loaded.descriptors().bytes() == 1131 * (16 + 2 * sizeof(float)));  // codes and range
  const cv::Mat raw = retriever.Describe(f.map.Read({100, 100, 40, 40}).Gray(), {});
  const std::vector<Candidate> a = index.TopK(raw, 3), b = loaded.TopK(raw, 3);
  for (int k = 0; k < 3; ++k) CHECK((a[k].patch == b[k].patch && a[k].score == b[k].score));
  // Saved again once loaded (its whole descriptors copied from its file): the same file.
  loaded.Save(f.dir.File("again.idx"), loaded_retriever);
  CHECK(test::ReadText(f.dir.File("again.idx")) == test::ReadText(f.dir.File("reduced.idx")));
  Config wide = Config::Parse("{descriptor_dims: 1024, reduction_samples: 1024}\n", "run.yaml");
  GLVL_CHECK_THROWS(IndexOptions::FromConfig(wide), std::invalid_argument,
                    "IndexOptions.descriptor_dims = 1024, must be >= 0 (0: never reduced) and "
                    "below reduction_samples (1024, the descriptors it is learned from)");
  // Not reduced: when off, when the descriptors are not longer, when the patches are too few.
  for (const auto& [dims, tiling] : {std::pair{0, TilingOptions{20, 10, TileUnit::kMeters}},
                                     {64, TilingOptions{20, 10, TileUnit::kMeters}},
                                     {16, TilingOptions{40, 10, TileUnit::kMeters}}}) {
    f.options.descriptor_dims = dims;
    f.options.tiling = tiling;
    ThumbnailRetriever own;
    const PatchIndex whole = PatchIndex::Build(f.map, f.options, *orb_detector, &own, "t");
    CHECK(whole.descriptors().reduction().empty());
    CHECK(whole.descriptors().Ranked(0).cols == 64);
  }
}


TEST_CASE("PatchIndex: the empty blocks of a sparse map are not read", "[retrieval]") {
  // 8192 x 8192 px (16 km2 at 0.5 m/px), data in one 256 px block: 256 patches of 512 px, of
  // which only the one holding the block is read and described.
  RegisterBuiltinPlugins();
  test::TempDir dir;
  const GeoMap map = WriteSparseMap(dir.File("sparse.tif"), {8192, 8192}, {1024, 1024, 256, 256});
  IndexOptions options;
  options.tiling.size = options.tiling.stride = 256;  // metres: 512 px
  Config sift = Config::Parse("name: sift\nmax_features: 300\n");
  const std::unique_ptr<Detector> detector = DetectorRegistry().Create(sift);
  Config vlad = Config::Parse("name: exhaustive\n");
  const std::unique_ptr<GlobalDescriptor> retriever = GlobalDescriptorRegistry().Create(vlad);
  const PatchIndex index = PatchIndex::Build(map, options, *detector, retriever.get(), "sparse");
  REQUIRE(index.entries().size() == 256);
  int with_data = 0;
  for (std::size_t i = 0; i < index.entries().size(); ++i) {
    const PatchIndex::Entry& entry = index.entries()[i];
    if (!entry.empty) {
      ++with_data;
      CHECK(entry.patch.window.contains({1024, 1024}));
      CHECK(index.PatchFeatures(static_cast<int>(i)).size() > 0);
    }
  }
  CHECK(with_data == 1);
  // The estimate counts, and samples, only the cell (here the patch) that holds it.
  const IndexEstimate estimate = PatchIndex::Estimate(map, options, *detector);
  CHECK(estimate.patches == 256);
  CHECK(estimate.cells == 256);
  CHECK(estimate.with_data == 1);
  CHECK(estimate.sampled == 1);
}

TEST_CASE("PatchIndex: save and load round trip exactly", "[retrieval]") {
  IndexFixture f;
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  const std::string path = f.dir.File("index.glvl");
  index.Save(path, *f.retriever);
  auto retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
  const PatchIndex loaded =
      PatchIndex::Load(path, f.map, f.options, retriever.get(), f.Signature());
  REQUIRE(loaded.entries().size() == index.entries().size());
  CHECK(loaded.geometry().scale() == index.geometry().scale());
  // The loaded index holds no local features: they are read from the file for each patch.
  CHECK_FALSE(index.cells().on_demand());
  CHECK(loaded.cells().on_demand());
  CHECK(loaded.cells().bytes() == 0);
  CHECK(index.cells().bytes() > 100000);
  for (std::size_t i = 0; i < index.entries().size(); ++i) {
    const auto& a = index.entries()[i];
    const auto& b = loaded.entries()[i];
    const Features fa = index.PatchFeatures(static_cast<int>(i));
    const Features fb = loaded.PatchFeatures(static_cast<int>(i));
    REQUIRE(fa.size() == fb.size());
    CHECK(a.patch.window == b.patch.window);
    CHECK(a.empty == b.empty);
    CHECK(cv::norm(fa.descriptors, fb.descriptors, cv::NORM_INF) == 0);
    CHECK(cv::norm(index.descriptors().Ranked(i), loaded.descriptors().Ranked(i), cv::NORM_INF) ==
          0);
    for (std::size_t k = 0; k < fa.size(); ++k) {
      REQUIRE(fa.keypoints[k].pt == fb.keypoints[k].pt);
      REQUIRE(fa.keypoints[k].size == fb.keypoints[k].size);
      REQUIRE(fa.keypoints[k].angle == fb.keypoints[k].angle);
      REQUIRE(fa.keypoints[k].response == fb.keypoints[k].response);
      REQUIRE(fa.keypoints[k].octave == fb.keypoints[k].octave);
    }
  }
  // Another index saved over the file (a rename, as Save() does): the loaded one still reads its
  // own.
  Config orb = Config::Parse("{name: orb, max_features: 100}");
  auto other_retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
  const PatchIndex other = PatchIndex::Build(f.map, f.options, *DetectorRegistry().Create(orb),
                                             other_retriever.get(), "o");
  other.Save(path, *other_retriever);
  CHECK(cv::norm(loaded.PatchFeatures(3).descriptors, index.PatchFeatures(3).descriptors,
                 cv::NORM_INF) == 0);
  // The loaded retriever describes like the one that built the index.
  const Features features = index.PatchFeatures(3);
  CHECK(cv::norm(f.retriever->Describe({}, features), retriever->Describe({}, features),
                 cv::NORM_INF) == 0);
}

TEST_CASE("PatchIndex: local descriptors as half floats: near the bytes, saved exactly, signed",
          "[retrieval]") {
  IndexFixture f;
  const PatchIndex bytes =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  Config index_block = Config::Parse(
      "{tiling: {size: 100, stride: 50}, min_resolution_m: 0.5, upsample: 1, "
      "local_descriptors: half}");
  const IndexOptions half_options = IndexOptions::FromConfig(index_block);
  REQUIRE(half_options.local_descriptors == DescriptorPrecision::kHalf);
  const std::string signature = PatchIndex::Signature(
      f.map, half_options, f.detector_block.ToYaml(), f.retriever_block.ToYaml());
  CHECK_THAT(signature, Catch::Contains("local_descriptors: half\n"));
  auto retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
  const PatchIndex half =
      PatchIndex::Build(f.map, half_options, *f.detector, retriever.get(), signature);
  CHECK(half.cells().precision() == DescriptorPrecision::kHalf);
  // The same features; their descriptors differ by the bytes' rounding (RootSIFT rows span
  // about 0.4: within 0.0008), the half floats' being far finer (CompactDescriptors' test).
  const Features fh = half.PatchFeatures(4), fb = bytes.PatchFeatures(4);
  REQUIRE(fh.size() == fb.size());
  REQUIRE(fh.size() > 0);
  for (std::size_t k = 0; k < fh.size(); ++k) REQUIRE(fh.keypoints[k].pt == fb.keypoints[k].pt);
  const double difference = cv::norm(fh.descriptors, fb.descriptors, cv::NORM_INF);
  CHECK(difference > 0);
  CHECK(difference < 0.002);
  const std::string path = f.dir.File("half.glvl");
  half.Save(path, *retriever);
  auto loaded_retriever = GlobalDescriptorRegistry().Create(f.retriever_block);
  const PatchIndex loaded =
      PatchIndex::Load(path, f.map, half_options, loaded_retriever.get(), signature);
  for (std::size_t i = 0; i < half.entries().size(); ++i) {
    CHECK(cv::norm(half.PatchFeatures(static_cast<int>(i)).descriptors,
                   loaded.PatchFeatures(static_cast<int>(i)).descriptors, cv::NORM_INF) == 0);
  }
  // An index in bytes is not one in half floats: the signature says which.
  GLVL_CHECK_THROWS(PatchIndex::Load(path, f.map, f.options, f.retriever.get(), f.Signature()),
                    std::invalid_argument,
                    "the index has 'local_descriptors: half', this run 'local_descriptors: bytes'");
  Config bad = Config::Parse("{local_descriptors: float}", "run.yaml");
  GLVL_CHECK_THROWS(IndexOptions::FromConfig(bad), std::invalid_argument,
                    "run.yaml: local_descriptors = 'float', must be one of bytes, half");
}

TEST_CASE("PatchIndex: refuses an index made for another map, tiling or detector", "[retrieval]") {
  IndexFixture f;
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  const std::string path = f.dir.File("index.glvl");
  index.Save(path, *f.retriever);

  IndexOptions other_tiling = f.options;
  other_tiling.tiling.stride = 40;
  const std::string tiling_signature = PatchIndex::Signature(
      f.map, other_tiling, f.detector_block.ToYaml(), f.retriever_block.ToYaml());
  GLVL_CHECK_THROWS(
      PatchIndex::Load(path, f.map, other_tiling, f.retriever.get(), tiling_signature),
      std::invalid_argument, "was built for another map or configuration");
  CHECK_THROWS_WITH(
      PatchIndex::Load(path, f.map, other_tiling, f.retriever.get(), tiling_signature),
      Catch::Contains("the index has 'tiling: 100 50 m', this run 'tiling: 100 40 m'"));

  const GeoMap other_map = WriteSyntheticMap(f.dir.File("other.tif"), {800, 600}, 0.4, 11);
  const std::string map_signature = PatchIndex::Signature(
      other_map, f.options, f.detector_block.ToYaml(), f.retriever_block.ToYaml());
  GLVL_CHECK_THROWS(PatchIndex::Load(path, other_map, f.options, f.retriever.get(), map_signature),
                    std::invalid_argument, "map: ");

  const std::string detector_signature =
      PatchIndex::Signature(f.map, f.options, "{name: orb}\n", f.retriever_block.ToYaml());
  GLVL_CHECK_THROWS(PatchIndex::Load(path, f.map, f.options, f.retriever.get(), detector_signature),
                    std::invalid_argument, "another map or configuration");
}

TEST_CASE("PatchIndex: a map is keyed by its file, however its path is written", "[retrieval]") {
  IndexFixture f;
  const auto signature = [&](const GeoMap& map) {
    return PatchIndex::Signature(map, f.options, f.detector_block.ToYaml(),
                                 f.retriever_block.ToYaml());
  };
  // A run in the map's folder, naming it relatively.
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(f.dir.File(""));
  const std::string relative = signature(GeoMap::Open("./map.tif"));
  std::filesystem::current_path(cwd);
  CHECK(relative == f.Signature());
  std::filesystem::create_symlink(f.dir.File("map.tif"), f.dir.File("link.tif"));
  CHECK(signature(GeoMap::Open(f.dir.File("link.tif"))) == f.Signature());
  // Another file with the same pixels and georeference is another map.
  std::filesystem::copy_file(f.dir.File("map.tif"), f.dir.File("copy.tif"));
  CHECK(signature(GeoMap::Open(f.dir.File("copy.tif"))) != f.Signature());
}

TEST_CASE("PatchIndex: a corrupt or foreign file is an I/O error", "[retrieval]") {
  IndexFixture f;
  test::WriteText(f.dir.File("junk.glvl"), "this is not an index");
  GLVL_CHECK_THROWS(
      PatchIndex::Load(f.dir.File("junk.glvl"), f.map, f.options, f.retriever.get(), f.Signature()),
      std::runtime_error, "");
  const PatchIndex index =
      PatchIndex::Build(f.map, f.options, *f.detector, f.retriever.get(), f.Signature());
  index.Save(f.dir.File("index.glvl"), *f.retriever);
  const std::string bytes = test::ReadText(f.dir.File("index.glvl"));
  test::WriteText(f.dir.File("truncated.glvl"), bytes.substr(0, bytes.size() / 2));
  GLVL_CHECK_THROWS(PatchIndex::Load(f.dir.File("truncated.glvl"), f.map, f.options,
                                     f.retriever.get(), f.Signature()),
                    std::runtime_error, "truncated or corrupt");
  GLVL_CHECK_THROWS(PatchIndex::Load(f.dir.File("absent.glvl"), f.map, f.options, f.retriever.get(),
                                     f.Signature()),
                    std::runtime_error, "cannot read");
  // Cell 0's keypoints (after the header: three doubles, the norm, the margin, the count, the
  // cell's data rectangle, then the matrix's rows and cols) said to be ints (CV_32S, as large as
  // floats) instead of floats: refused, naming the cell.
  std::uint32_t magic_size = 0;
  bytes.copy(reinterpret_cast<char*>(&magic_size), 4);
  const std::size_t type_at =
      4 + magic_size + 4 + 4 + f.Signature().size() + 3 * 8 + 3 * 4 + 4 * 4 + 2 * 4;
  std::string damaged = bytes;
  const std::int32_t ints = CV_32S;
  damaged.replace(type_at, 4, reinterpret_cast<const char*>(&ints), 4);
  test::WriteText(f.dir.File("damaged.glvl"), damaged);
  GLVL_CHECK_THROWS(PatchIndex::Load(f.dir.File("damaged.glvl"), f.map, f.options,
                                     f.retriever.get(), f.Signature()),
                    std::runtime_error, "damaged.glvl': feature cell 0 is corrupt (");
}

TEST_CASE("PatchIndex: holes in a tile set are never candidates", "[retrieval]") {
  test::TempDir dir;
  const GeoMap map = WriteTileSetWithHole(dir.path().string());
  RegisterBuiltinPlugins();
  Config config = Config::Parse("{name: sift, max_features: 300}");
  auto detector = DetectorRegistry().Create(config);
  Config exhaustive = Config::Parse("{name: exhaustive}");
  auto retriever = GlobalDescriptorRegistry().Create(exhaustive);
  IndexOptions options;
  options.tiling = {100, 100, TileUnit::kMeters};
  options.min_resolution_m = 0.5;
  options.upsample = 1;
  const PatchIndex index = PatchIndex::Build(map, options, *detector, retriever.get(), "sig");
  int empty = 0;
  for (const auto& entry : index.entries()) empty += entry.empty;
  CHECK(empty > 0);
  CHECK(index.TopK({}, 0).size() == index.entries().size() - empty);
}

}  // namespace
}  // namespace glvl
