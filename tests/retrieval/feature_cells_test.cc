#include "libglvl/retrieval/feature_cells.h"

#include <opencv2/imgcodecs.hpp>

#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

struct CellsFixture {
  test::TempDir dir;
  GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {850, 600}, 0.5, 11);
  std::unique_ptr<Detector> detector;
  CellsFixture() {
    RegisterBuiltinPlugins();
    Config sift = Config::Parse("{name: sift, max_features: 100000}");
    detector = DetectorRegistry().Create(sift);
  }
  FeatureCells Detect(const IndexGeometry& geometry) const {
    FeatureCells cells({map.width(), map.height()}, 200, detector->ContextPx(), detector->Norm());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      cells.Set(i, cells.Detect(i, map, geometry, *detector));
    }
    return cells;
  }
};

TEST_CASE("FeatureCells: the grid, and a window's features gathered from its cells",
          "[retrieval]") {
  CellsFixture f;
  const FeatureCells cells = f.Detect(IndexGeometry(1.0));
  // 850 x 600 px in cells of 200: 5 x 3, the last column 50 px wide.
  REQUIRE(cells.size() == 15);
  CHECK(cells.Window(4) == cv::Rect(800, 0, 50, 200));
  CHECK(cells.Window(5) == cv::Rect(0, 200, 200, 200));
  CHECK(cells.layout() == FeatureCells::Layout::kGrid);
  CHECK(cells.Overlapping({150, 150, 100, 100}) == std::vector<std::size_t>{0, 1, 5, 6});
  CHECK(cells.Overlapping({200, 0, 200, 200}) == std::vector<std::size_t>{1});
  CHECK(cells.Overlapping({900, 0, 10, 10}).empty());
  std::size_t stored = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const FeatureCells::Cell& cell = cells.cell(i);
    CHECK(cell.data == cells.Window(i));  // the synthetic map has data everywhere
    stored += cell.keypoints.size();
    // A cell's own window gathers exactly its features, in its order.
    const Features own = cells.Gather(cells.Window(i));
    REQUIRE(own.size() == cell.keypoints.size());
    for (std::size_t k = 0; k < own.size(); ++k) {
      REQUIRE(own.keypoints[k].pt == cell.keypoints[k].pt);
    }
  }
  // A window across four cells: every feature inside it, once, strongest first.
  const cv::Rect window(150, 150, 200, 200);
  const Features features = cells.Gather(window);
  std::size_t inside = 0;
  for (std::size_t i : cells.Overlapping(window)) {
    for (const cv::KeyPoint& k : cells.cell(i).keypoints) {
      inside += k.pt.x >= 149.5 && k.pt.x < 349.5 && k.pt.y >= 149.5 && k.pt.y < 349.5;
    }
  }
  REQUIRE(features.size() == inside);
  CHECK(features.size() > 40);
  CHECK(features.descriptors.rows == static_cast<int>(inside));
  CHECK(features.descriptors.type() == CV_32F);
  CHECK(features.extent == cv::Rect2d(149.5, 149.5, 200, 200));
  for (std::size_t k = 1; k < features.size(); ++k) {
    REQUIRE_FALSE(StrongerKeypoint(features.keypoints[k], features.keypoints[k - 1]));
  }
  // The whole map gathers every stored feature.
  CHECK(cells.Gather({0, 0, 850, 600}).size() == stored);
}

TEST_CASE("FeatureCells: with their margin, cells find the features of the whole map",
          "[retrieval]") {
  // SIFT over the whole map at once against SIFT per cell: the keypoints away from the map's
  // edge are found at the same positions, those at the cells' edges included (without the
  // margin, a cell's border would hide them).
  CellsFixture f;
  for (double scale : {1.0, 0.5}) {
    CAPTURE(scale);
    const IndexGeometry geometry(scale);
    const cv::Rect all(0, 0, f.map.width(), f.map.height());
    const MapPatch pixels = f.map.Read(all, geometry.ReadSize(all));
    Features whole = f.detector->Detect(pixels.Gray(), pixels.mask);
    geometry.ToMapPixels(all, &whole.keypoints);
    const Features cells = f.Detect(geometry).Gather(all);
    int same = 0, total = 0, at_cell_edges = 0;
    for (const cv::KeyPoint& k : whole.keypoints) {
      if (k.pt.x < 20 || k.pt.y < 20 || k.pt.x > all.width - 20 || k.pt.y > all.height - 20) {
        continue;
      }
      ++total;
      const bool near_edge =
          std::min(std::fmod(k.pt.x, 200.f), 200 - std::fmod(k.pt.x, 200.f)) < 8 ||
          std::min(std::fmod(k.pt.y, 200.f), 200 - std::fmod(k.pt.y, 200.f)) < 8;
      for (const cv::KeyPoint& c : cells.keypoints) {
        if (cv::norm(c.pt - k.pt) < 0.01) {
          ++same;
          at_cell_edges += near_edge;
          break;
        }
      }
    }
    CAPTURE(same, total, at_cell_edges);
    CHECK(same >= 0.85 * total);
    CHECK(at_cell_edges > 20);
  }
}

TEST_CASE("FeatureCells: a cell's data box, and cells without data", "[retrieval]") {
  // A tile set of two 400 px tiles side by side, the right one missing: a hole.
  RegisterBuiltinPlugins();
  test::TempDir dir;
  const GeoMap map = WriteTileSetWithHole(dir.path().string());
  REQUIRE(map.width() == 800);
  REQUIRE(map.height() == 400);
  Config sift = Config::Parse("{name: sift, max_features: 300}");
  const auto detector = DetectorRegistry().Create(sift);
  // Cells of 300 px: 3 x 2; the middle column holds the tile's edge at x = 400.
  FeatureCells cells({800, 400}, 300, 32, DescriptorNorm::kL2);
  const IndexGeometry geometry(1.0);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    cells.Set(i, cells.Detect(i, map, geometry, *detector));
  }
  CHECK(cells.cell(0).data == cv::Rect(0, 0, 300, 300));
  CHECK(cells.cell(1).data == cv::Rect(300, 0, 100, 300));
  CHECK(cells.cell(2).data.empty());
  CHECK(cells.cell(2).keypoints.empty());
  for (const cv::KeyPoint& k : cells.cell(1).keypoints) REQUIRE(k.pt.x < 400);
  CHECK(cells.HasData({350, 0, 100, 100}));
  CHECK_FALSE(cells.HasData({450, 0, 300, 300}));  // cell 1's window, not its data
  CHECK(cells.Gather({600, 0, 200, 400}).empty());
  Config orb = Config::Parse("{name: orb}");
  const auto binary = DetectorRegistry().Create(orb);
  GLVL_CHECK_THROWS(cells.Detect(0, map, geometry, *binary), std::invalid_argument,
                    "a L2 store given detector 'orb'");
}

}  // namespace
}  // namespace glvl
