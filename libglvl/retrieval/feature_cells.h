// FeatureCells: an index's local features, held once per detection window ("cell") and kept
// compact, from which every patch's features are taken.
//
// Two layouts, chosen by the detector (Detector::ContextPx()):
//  - kGrid, for a detector whose features depend only on the pixels near them (SIFT, ORB): the
//    cells are a grid of non-overlapping squares the side of a patch. An index's patches overlap
//    (150 m every 75 m: each map pixel lies in four of them); detected per patch, every pixel
//    would be read and detected four times and every feature stored four times. A patch overlaps
//    at most four cells and gathers about as many features as it would have detected itself (the
//    detector's max_features per cell). A cell is read with the detector's ContextPx() index
//    pixels of the map around it, so that features near its edge are found as in the whole map;
//    only those whose pixel lies in the cell proper are kept.
//  - kPatches, for a detector that normalises its image as a whole (XFeat): one cell per patch,
//    read as it is. Gathered from four cells, each normalised on its own, a patch's descriptors
//    would mix four contexts: on the xBD cross-date scene that cost 11 of 58% of the frames within
//    5 m and VLAD's recall@1 fell from 66 to 53%.
// Descriptors are stored as CompactDescriptors.
#pragma once

#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "libglvl/feature/compact_descriptors.h"
#include "libglvl/feature/detector.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/retrieval/index_geometry.h"
#include "libglvl/util/binary_io.h"

namespace glvl {

class FeatureCells {
 public:
  enum class Layout { kGrid, kPatches };

  struct Cell {
    cv::Rect data;  // the bounding box of the cell's map pixels with data; empty: none
    std::vector<cv::KeyPoint> keypoints;  // map pixels, strongest first (StrongerKeypoint)
    CompactDescriptors descriptors;       // one row per keypoint
  };

  FeatureCells() = default;
  // kGrid: cells of `side` map pixels from the top-left corner of a map of `map_size` pixels
  // (those of the last row and column cut by the map's edge), read with `margin_px` (> 0) index
  // pixels around them.
  FeatureCells(cv::Size map_size, int side, int margin_px, DescriptorNorm norm,
               DescriptorPrecision precision = DescriptorPrecision::kBytes);
  // kPatches: one cell per window.
  FeatureCells(cv::Size map_size, std::vector<cv::Rect> windows, DescriptorNorm norm,
               DescriptorPrecision precision = DescriptorPrecision::kBytes);

  Layout layout() const { return layout_; }
  // Index pixels read around a cell: 0 with kPatches.
  int margin_px() const { return margin_px_; }
  std::size_t size() const { return cells_.size(); }
  DescriptorNorm norm() const { return norm_; }
  // How float descriptors are kept (CompactDescriptors); a loaded cell in another is refused.
  DescriptorPrecision precision() const { return precision_; }
  // Cell i's window in map pixels (kGrid: row-major).
  cv::Rect Window(std::size_t i) const;
  // Cell i as held: an on-demand store holds only its data box (Fetch() reads the rest).
  const Cell& cell(std::size_t i) const { return cells_[i]; }
  // Cell i's number of features, held or not.
  std::size_t FeatureCount(std::size_t i) const { return counts_[i]; }
  // kGrid: the cells whose windows overlap `window`.
  std::vector<std::size_t> Overlapping(const cv::Rect& window) const;

  // Reads cell i of `map` at the index resolution (kGrid: with its margin) and detects its
  // features, masked to the map's valid pixels (off their edge) and to the cell proper. A cell GDAL
  // knows to be empty (a sparse GeoTIFF's unwritten blocks) is not read. With `gray`, the gray
  // pixels read are returned there (empty when none were). Thread-safe as far as `map` and
  // `detector` are.
  Cell Detect(std::size_t i, const GeoMap& map, const IndexGeometry& geometry,
              const Detector& detector, cv::Mat* gray = nullptr) const;
  // Stores cell i. Past SpillBeyond()'s bytes of features held, the features are written to the
  // store's spill file instead and read again when asked for (its data box is held).
  void Set(std::size_t i, Cell cell);
  // A build's memory bound: features beyond `bytes` held are spilled to a temporary file (in the
  // system's temporary folder, TMPDIR: unlinked once open, so it is gone with the last copy of
  // the store or with the process), as a loaded index reads its own: a region's build then
  // holds about `bytes` of features, the rest costing a read from the file (usually still in the
  // page cache) each time a patch gathers them.
  void SpillBeyond(std::size_t bytes) { spill_beyond_ = bytes; }
  // True when some cells' features are in the spill file.
  bool spilled() const { return spill_ != nullptr; }

  // Cell i's features, descriptors decoded, extent its window.
  Features CellFeatures(std::size_t i) const;
  // kGrid: the features in map window `window`, from every cell it overlaps, strongest first,
  // descriptors decoded, extent the window's: what the window would have detected.
  Features Gather(const cv::Rect& window) const;
  // kGrid: true when the cells have map data inside `window`.
  bool HasData(const cv::Rect& window) const;
  // Bytes of the keypoints and descriptors held.
  std::size_t bytes() const;

  void Save(BinaryWriter* out) const;
  // Reads the cells Save() wrote into these (constructed with the same layout, map and cells):
  // throws std::runtime_error naming `where` and the cell when a cell does not have the shapes
  // Save() writes or its descriptors differ in length from another's. With `on_demand_path` (the
  // file `in` reads), every cell is checked but only its data box kept: its features are read
  // from the file again when asked for (Fetch(), Gather(), CellFeatures()), so that the store
  // takes memory only for the cells at hand. The file stays open: replaced (as an index is, by
  // renaming a new file over it), the store still reads the one it loaded.
  void Load(BinaryReader* in, const std::string& where, const std::string& on_demand_path = "");
  // Cells [begin, end) alone, as Save() writes all of them (a shard of a sharded build,
  // PatchIndex::BuildShard), and read back into the same cells of a store with the same layout,
  // stored by Set() (held, or spilled past SpillBeyond()).
  void SaveRange(BinaryWriter* out, std::size_t begin, std::size_t end) const;
  void LoadRange(BinaryReader* in, std::size_t begin, std::size_t end, const std::string& where,
                 const std::string& on_demand_path = "");
  // True for a store that reads its cells' features from its file.
  bool on_demand() const { return source_ != nullptr; }
  // Cell i, with its features: held, or read from the file.
  Cell Fetch(std::size_t i) const;

 private:
  const Cell& Held(std::size_t i, std::vector<Cell>* fetched) const;
  // True when cell i's features are in the file (loaded or spilled), not held.
  bool InFile(std::size_t i) const { return source_ && spans_[i].second > 0; }

  Layout layout_ = Layout::kGrid;
  cv::Size map_size_;
  int side_ = 1, cols_ = 0, margin_px_ = 0;  // kGrid
  std::vector<cv::Rect> windows_;             // kPatches
  DescriptorNorm norm_ = DescriptorNorm::kL2;
  DescriptorPrecision precision_ = DescriptorPrecision::kBytes;
  std::vector<Cell> cells_;
  std::vector<std::size_t> counts_;  // features per cell
  std::shared_ptr<const PositionalFile> source_;  // the file an on-demand store reads from
  std::size_t spill_beyond_ = static_cast<std::size_t>(-1);
  std::size_t held_bytes_ = 0;
  std::shared_ptr<BinaryWriter> spill_;  // the spill file, its partial file never renamed
  // An on-demand store's cells: where each one's features start in the file, and how many bytes
  // (0 for a cell held).
  std::vector<std::pair<std::uintmax_t, std::uintmax_t>> spans_;
};

// Keypoints as N x 6 floats (x, y, size, angle, response, octave), as index files store them.
cv::Mat KeypointsToMat(const std::vector<cv::KeyPoint>& keypoints);
std::vector<cv::KeyPoint> MatToKeypoints(const cv::Mat& mat);

}  // namespace glvl
