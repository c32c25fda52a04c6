// PatchIndex: the map cut into overlapping patches, each with its local features and global
// descriptor, built once per map and configuration, saved to and loaded from a file.
//
// Patches are read from the map at the index resolution (see IndexOptions), so a fine map is
// matched at a resolution the frames can support, a coarse one is enlarged, and a 50,000 px map
// never has to fit in memory. Local features are stored in map pixel
// coordinates (glvl convention), ready for a homography into the map.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/feature/detector.h"
#include "libglvl/feature/features.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/tiling.h"
#include "libglvl/retrieval/feature_cells.h"
#include "libglvl/retrieval/global_descriptor.h"
#include "libglvl/retrieval/index_geometry.h"
#include "libglvl/retrieval/patch_descriptors.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/progress.h"

namespace glvl {

struct IndexOptions {
  // How the map is cut into patches.
  TilingOptions tiling;
  // Patches are read at the map's resolution divided by `upsample`, but never finer than
  // `min_resolution_m` metres per pixel: index m/px = max(map m/px / upsample, min_resolution_m).
  // Reading a coarse map enlarged (bicubic) lets the detector use the detail that frames have
  // and the map has smoothed away: on the brighton orthophoto (0.5 m/px) upsample 2 more than
  // doubles the inliers. Sub-metre fixes need no finer than about 0.25 m/px.
  double min_resolution_m = 0.25;  // > 0
  double upsample = 2;             // >= 1
  // A second, finer level (the Localizer's): with fine_upsample > upsample, the map is also
  // indexed at max(map m/px / fine_upsample, min_resolution_m), and a frame whose shorter side
  // would be under fine_frame_px pixels at the main level's resolution is matched there instead.
  // A detector without a scale space (XFeat) needs both: frames of another date match a coarse
  // map best at its own resolution, but a low flight's small footprint leaves too few pixels
  // there. 0 (the default): one level.
  double fine_upsample = 0;
  int fine_frame_px = 240;  // > 0
  // Seed for anything random in building the index (the VLAD vocabulary).
  int seed = 0;
  // Build() refuses a map that would give more patches than this, before reading any pixel, with
  // a message naming the count, the map and this key: a map far larger than meant, or a tiling
  // far finer, would otherwise run for hours. 250000 patches of the default tiling (150 m every
  // 75 m) cover about 1400 km2. 0: no limit.
  int max_patches = 250000;
  // A region's global descriptors reduced (DescriptorReduction): with at least
  // `reduction_samples` patches with data and descriptors longer than `descriptor_dims`, each is
  // projected onto that many principal components, learned from `reduction_samples` patches'
  // descriptors, whitened when `whiten`, and kept a byte per value. VLAD over SIFT is 8192 floats
  // a patch (32 KB: 6 GB at 1000 km2, all of it read per frame); 1024 is 1 KB. A smaller index
  // keeps its descriptors whole. 0: never reduced. Chosen on the 1,000 km2 benchmark row (1,936
  // mirrored copies of one map, PatchDescriptors): 1024 whitened components learned from 4096
  // patches put the right patch in the top 5 for 18 to 20 of its 20 frames (every one of them
  // localized within 5 m); 256 learned from 1024, for 60%. Learning takes about 40 s on 2 cores
  // (LAPACK), so maps below 4096 patches (about 25 km2 at 1 m/px) are not reduced.
  int descriptor_dims = 1024;  // >= 0, below reduction_samples
  int reduction_samples = 4096;
  bool whiten = true;
  // How the map's local float descriptors are kept (CompactDescriptors): "bytes", a byte per
  // value (RootSIFT loses nothing that matters, as in COLMAP), or "half", two (learned ones:
  // XFeat's lost fits as bytes; the XFeat presets set it). Binary descriptors stay as they are.
  DescriptorPrecision local_descriptors = DescriptorPrecision::kBytes;
  // Local features a build (or a merge) holds in memory, in MB; beyond them, each cell's go to a
  // temporary file and are read back when a patch gathers them (FeatureCells::SpillBeyond): a
  // region's build holds about this much, whatever the map's size (sift: about 10 MB per km2).
  // The index does not depend on it. >= 0.
  int build_memory_mb = 2048;

  bool IsValid(std::string* error) const;
  // Reads the fields and a `tiling` block.
  static IndexOptions FromConfig(Config& block);
  Config ToConfig() const;
  // The index resolution on `map`, metres per index pixel: max(map m/px / upsample,
  // min_resolution_m).
  double Resolution(const GeoMap& map) const;
  // The options of each level the Localizer builds for `map`: these, and with fine_upsample > 0
  // the fine level (upsample = fine_upsample, no further level) unless min_resolution_m makes it
  // as coarse as the main one (a map finer than min_resolution_m: both would be the same index).
  std::vector<IndexOptions> Levels(const GeoMap& map) const;
};
void Bind(Config& block, IndexOptions* o);

// What building an index will take, extrapolated from a few of its patches (PatchIndex::Estimate).
struct IndexEstimate {
  std::size_t patches = 0;    // the tiling's
  std::size_t cells = 0;      // feature cells (FeatureCells), where the features are detected
  std::size_t with_data = 0;  // cells GDAL does not know to be empty (GeoMap::MayHaveData)
  int sampled = 0;            // cells read and detected for the estimate
  double seconds = 0;         // reading and detecting every cell with data (in parallel), about
  // Describing every patch with data, about (given a retriever: 0 without, or when the sample
  // has too few features to train it on).
  double describe_seconds = 0;
  double bytes = 0;           // the local features the index file holds, about
};

class PatchIndex {
 public:
  struct Entry {
    Patch patch;         // geometry: window in map pixels, WGS 84 footprint
    bool empty = false;  // the patch has no map data (a hole in a tile set): never a candidate
  };

  // Builds the index: detects the map's local features once per feature cell (FeatureCells: a
  // grid of patch-sized cells for a detector with a ContextPx(), else the patches themselves;
  // read at the index resolution, masked to the map's valid pixels), trains `retriever` if it
  // learns (on the features of at most kTrainingCells cells, evenly spread), then describes every
  // patch from its features and, for a retriever that describes pixels, its pixels read at the
  // index resolution (as they were read for detection, with the patches layout). `signature`
  // names everything the index depends on (see Signature()). `progress` is told each stage
  // as a count of its own, from 1: the cells detected (done, cells), then, unless each patch
  // was described as its cell was read, the patches described (done, patches); a ProgressBar
  // draws each stage on its line, with its own time left.
  static PatchIndex Build(const GeoMap& map, const IndexOptions& options, const Detector& detector,
                          GlobalDescriptor* retriever, const std::string& signature,
                          const ProgressCallback& progress = {});

  // A sharded build, for a map beyond one machine or to use several: BuildShard() detects the
  // feature cells of shard `shard` (0-based) of `count` (ShardCells(): contiguous runs, as even as
  // the count allows) and saves them to `path`; once every shard is built, Merge() reads them all
  // and does the rest of Build() (training, describing, reducing): the same index, exactly, as
  // Build() gives (tested). Shards are independent processes that share only the map and the
  // folder they write to (apps/cluster/build_index.py runs them on a Dask cluster). Merge() holds
  // the cells as Build() does (up to IndexOptions::build_memory_mb of features). Throws
  // std::invalid_argument for a shard of another map or configuration or a shard given twice;
  // std::runtime_error for a damaged one, one of another version, or shards of another count.
  // build_seconds() of a merged index adds the shards' and the merge's seconds. Merge()'s
  // `progress` stages: the shards read (done, shards), then the patches described.
  static void BuildShard(const GeoMap& map, const IndexOptions& options, const Detector& detector,
                         const std::string& signature, int shard, int count,
                         const std::string& path, const ProgressCallback& progress = {});
  static PatchIndex Merge(const GeoMap& map, const IndexOptions& options, const Detector& detector,
                          GlobalDescriptor* retriever, const std::string& signature,
                          const std::vector<std::string>& shards,
                          const ProgressCallback& progress = {});
  // Cells [first, second) of `cells` for shard `shard` of `count`.
  static std::pair<std::size_t, std::size_t> ShardCells(std::size_t cells, int shard, int count);

  // Reads and detects up to `samples` feature cells, spread evenly over those that may have data,
  // and extrapolates the build's time (the reading and detection, most of it) and the size of its
  // local features on disk. Given a `retriever` (a fresh one: it is trained on the sampled cells),
  // also the time to describe the patches, each sampled cell described as a patch (a patch
  // gathers about a cell's features). A region's reduction (IndexOptions::descriptor_dims) comes
  // on top. Costs `samples` cells of the build; nothing is kept.
  static IndexEstimate Estimate(const GeoMap& map, const IndexOptions& options,
                                const Detector& detector, int samples = 8,
                                GlobalDescriptor* retriever = nullptr);

  // Loads an index saved by Save(), checking all of it, but keeps only its patches and global
  // descriptors in memory: the local features are read from the file when a patch's are asked
  // for (PatchFeatures(), FeatureCells::on_demand()), so a region's index takes memory only for
  // the candidates at hand. Throws std::invalid_argument when the file was built for
  // another map, tiling, detector or retriever than `signature` describes (the message shows
  // what differs), std::runtime_error when it is unreadable or from another glvl format version.
  static PatchIndex Load(const std::string& path, const GeoMap& map, const IndexOptions& options,
                         GlobalDescriptor* retriever, const std::string& signature);
  void Save(const std::string& path, const GlobalDescriptor& retriever) const;

  // The text an index is keyed by: map identity (path, size, geotransform, CRS), the index
  // options and the detector and retriever config blocks, as YAML.
  // `feature_context_px` is the detector's ContextPx(), which decides how the map is detected
  // (FeatureCells), so that an index is rebuilt when a plugin's context changes.
  static std::string Signature(const GeoMap& map, const IndexOptions& options,
                               const std::string& detector_yaml, const std::string& retriever_yaml,
                               int feature_context_px = 0);

  // The `k` best patches for a frame's global descriptor (the retriever's, or one of entries()'
  // own), best first (PatchDescriptors::Rank: a region's index ranks by the reduced descriptors,
  // then its shortlist by the whole ones). With an empty descriptor (exhaustive retrieval), every
  // non-empty patch, in patch order; with k <= 0, every one ranked. With `allowed` (one flag per
  // entry; empty: all), only the flagged patches (a position prior's), and only they are scored.
  std::vector<Candidate> TopK(const cv::Mat& descriptor, int k,
                              const std::vector<char>& allowed = {}) const;

  // Cells whose features train a learning retriever (VLAD) at most: enough for its vocabulary
  // (VLAD samples 60000 features of them), bounded for a region's map.
  static constexpr int kTrainingCells = 256;

  const std::vector<Entry>& entries() const { return entries_; }
  // Patch `patch`'s local features as a detector returns them (keypoints in map pixels, strongest
  // first, descriptors decoded, extent its window), from the feature cells.
  Features PatchFeatures(int patch) const;
  const FeatureCells& cells() const { return cells_; }
  // The global descriptors, whole and, for a region's index, reduced.
  const PatchDescriptors& descriptors() const { return descriptors_; }
  // Metres per pixel the patches were read at, and the index <-> map pixel conversions.
  double resolution_m() const { return resolution_m_; }
  const IndexGeometry& geometry() const { return geometry_; }
  // Seconds Build() took (for a loaded index, when it was built).
  double build_seconds() const { return build_seconds_; }
  const std::string& signature() const { return signature_; }

 private:
  // Build()'s first part: the options checked, the patches and their feature cells, undetected.
  static PatchIndex Start(const GeoMap& map, const IndexOptions& options, const Detector& detector,
                          const std::string& signature);
  // Patch i's descriptor from its features and `gray` (its pixels, or empty).
  void DescribePatch(std::size_t i, const cv::Mat& gray, const GlobalDescriptor& retriever);
  // Every patch with data described from its features and, for a retriever that describes
  // pixels, its pixels, read again (a build holds no map pixels beyond the cell or patch at
  // hand): in parallel (OpenCV's threads) when the retriever allows it (ConcurrentDescribe()),
  // each descriptor stored and `progress` told one call at a time. The index does not depend on
  // the threads.
  void DescribePatches(const GeoMap& map, const GlobalDescriptor& retriever,
                       const ProgressCallback& progress);
  // Build()'s last part, once every cell is detected: the patches without data marked, the
  // retriever trained, every patch described (unless `described`), the descriptors reduced.
  void Finish(const GeoMap& map, const IndexOptions& options, GlobalDescriptor* retriever,
              bool described, const ProgressCallback& progress);

  std::vector<Entry> entries_;
  FeatureCells cells_;
  PatchDescriptors descriptors_;
  double resolution_m_ = 0;
  IndexGeometry geometry_;
  double build_seconds_ = 0;
  std::string signature_;
};

}  // namespace glvl
