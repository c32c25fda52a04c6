#include "libglvl/retrieval/patch_index.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <mutex>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "libglvl/util/binary_io.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {
namespace {

constexpr char kMagic[] = "GLVLINDX";
// 7: local descriptors in bytes or half floats (IndexOptions::local_descriptors); 6: a region's
// reduced global descriptors kept compact too (a byte per value); 5: global
// descriptors in PatchDescriptors (compact, and reduced for a region); 4: local
// features in FeatureCells (grid or per patch); 3: per patch, compact descriptors; 2: per patch,
// descriptors as detected.
constexpr std::uint32_t kFormatVersion = 7;
constexpr char kShardMagic[] = "glvl-index-shard";

// The feature cells of a detector of context `context_px` (Detector::ContextPx()) on `map` cut
// into `patches`: a grid of cells the patches' side (the first patch is a full one, or the whole
// map) read with that margin when it is local, else the patches' own windows.
FeatureCells MakeCells(const GeoMap& map, const std::vector<Patch>& patches, int context_px,
                       DescriptorNorm norm, DescriptorPrecision precision) {
  const cv::Size size(map.width(), map.height());
  if (context_px > 0) {
    const int side = std::max(patches.front().window.width, patches.front().window.height);
    return FeatureCells(size, side, context_px, norm, precision);
  }
  std::vector<cv::Rect> windows;
  for (const Patch& patch : patches) windows.push_back(patch.window);
  return FeatureCells(size, std::move(windows), norm, precision);
}

// The first line where two signatures differ, for the refusal message.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(sa, la));
    const bool more_b = static_cast<bool>(std::getline(sb, lb));
    if (!more_a && !more_b) return "";
    if (!more_a) la = "(nothing)";
    if (!more_b) lb = "(nothing)";
    if (la != lb) return "the index has '" + Trim(la) + "', this run '" + Trim(lb) + "'";
  }
}

// Up to `count` of `items`, evenly spread: the middle one of each of `count` equal runs.
std::vector<std::size_t> EvenlySpread(const std::vector<std::size_t>& items, std::size_t count) {
  count = std::min(count, items.size());
  std::vector<std::size_t> spread;
  for (std::size_t s = 0; s < count; ++s) {
    spread.push_back(items[(2 * s + 1) * items.size() / (2 * count)]);
  }
  return spread;
}

// True when patch i, of window `window`, has no map data as its cells know it: its own cell's data
// box with a cell per patch, else those of the grid cells it overlaps.
bool NoData(const FeatureCells& cells, std::size_t i, const cv::Rect& window) {
  return cells.layout() == FeatureCells::Layout::kPatches ? cells.cell(i).data.empty()
                                                         : !cells.HasData(window);
}

// Detects cells [begin, end) and stores them. A grid's in parallel (OpenCV's threads,
// cv::setNumThreads): a detector with local features is called from several threads at once,
// the map's reads are serialised by GeoMap; each cell's features depend on it alone, so the index
// does not depend on the threads. A cell per patch one at a time (a detector without local
// support need not be thread-safe), its gray pixels passed on. `detected` is told each cell, its
// pixels (a grid's: none) and the cells detected so far, in order, one call at a time.
using CellDetected = std::function<void(std::size_t i, const cv::Mat& gray, std::size_t done)>;
void DetectCells(const GeoMap& map, const IndexGeometry& geometry, const Detector& detector,
                 std::size_t begin, std::size_t end, FeatureCells* cells,
                 const CellDetected& detected) {
  if (cells->layout() == FeatureCells::Layout::kPatches) {
    for (std::size_t i = begin; i < end; ++i) {
      cv::Mat gray;
      cells->Set(i, cells->Detect(i, map, geometry, detector, &gray));
      detected(i, gray, i - begin + 1);
    }
    return;
  }
  std::mutex mutex;
  std::size_t count = 0;
  cv::parallel_for_(cv::Range(static_cast<int>(begin), static_cast<int>(end)),
                    [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      FeatureCells::Cell cell = cells->Detect(i, map, geometry, detector);
      std::lock_guard<std::mutex> lock(mutex);
      cells->Set(i, std::move(cell));
      detected(i, cv::Mat(), ++count);
    }
  });
}

// The features of at most `max_cells` cells with features, evenly spread (as Estimate() samples),
// to train a retriever on.
std::vector<Features> TrainingFeatures(const FeatureCells& cells, std::size_t max_cells) {
  std::vector<std::size_t> with_features;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells.FeatureCount(i) > 0) with_features.push_back(i);
  }
  std::vector<Features> training;
  for (std::size_t i : EvenlySpread(with_features, max_cells)) {
    training.push_back(cells.CellFeatures(i));
  }
  return training;
}

// The reduction of an index's global descriptors (IndexOptions::descriptor_dims), learned from
// the whole descriptors of IndexOptions::reduction_samples of the patches with data, evenly
// spread; none (empty) when it is off, the patches are too few, or the descriptors are no longer
// than descriptor_dims.
DescriptorReduction LearnReduction(const IndexOptions& options,
                                   const std::vector<PatchIndex::Entry>& entries,
                                   const PatchDescriptors& descriptors) {
  std::vector<std::size_t> with_data;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].empty) with_data.push_back(i);
  }
  const std::size_t samples = options.reduction_samples;
  if (options.descriptor_dims == 0 || with_data.size() < samples ||
      descriptors.dims() <= options.descriptor_dims) {
    return {};
  }
  cv::Mat rows;
  for (std::size_t i : EvenlySpread(with_data, samples)) {
    const cv::Mat whole = descriptors.Whole(i);
    if (!whole.empty() && cv::countNonZero(whole) > 0) rows.push_back(whole);  // has features
  }
  if (rows.rows <= options.descriptor_dims) return {};
  return DescriptorReduction::Fit(rows, options.descriptor_dims, options.whiten);
}

}  // namespace

bool IndexOptions::IsValid(std::string* error) const {
  if (!tiling.IsValid(error)) return false;
  GLVL_REQUIRE(upsample >= 1, "IndexOptions.upsample", upsample, ">= 1");
  GLVL_REQUIRE(fine_upsample == 0 || fine_upsample > upsample, "IndexOptions.fine_upsample",
               fine_upsample, "0 (none) or > upsample (" << upsample << ")");
  GLVL_REQUIRE(max_patches >= 0, "IndexOptions.max_patches", max_patches, ">= 0 (0: no limit)");
  GLVL_REQUIRE(fine_frame_px > 0, "IndexOptions.fine_frame_px", fine_frame_px, "> 0");
  GLVL_REQUIRE(min_resolution_m > 0, "IndexOptions.min_resolution_m", min_resolution_m, "> 0");
  GLVL_REQUIRE(build_memory_mb >= 0, "IndexOptions.build_memory_mb", build_memory_mb, ">= 0");
  GLVL_REQUIRE(descriptor_dims >= 0 && descriptor_dims < reduction_samples,
               "IndexOptions.descriptor_dims", descriptor_dims,
               ">= 0 (0: never reduced) and below reduction_samples ("
                   << reduction_samples << ", the descriptors it is learned from)");
  return true;
}

void Bind(Config& block, IndexOptions* o) {
  BindBlock(block, "tiling", &o->tiling);
  block.Read("min_resolution_m", &o->min_resolution_m);
  block.Read("upsample", &o->upsample);
  block.Read("fine_upsample", &o->fine_upsample);
  block.Read("fine_frame_px", &o->fine_frame_px);
  block.Read("seed", &o->seed);
  block.Read("max_patches", &o->max_patches);
  block.Read("descriptor_dims", &o->descriptor_dims);
  block.Read("reduction_samples", &o->reduction_samples);
  block.Read("whiten", &o->whiten);
  ReadEnum(block, "local_descriptors", &o->local_descriptors, kDescriptorPrecisionNames);
  block.Read("build_memory_mb", &o->build_memory_mb);
}

IndexOptions IndexOptions::FromConfig(Config& block) { return ReadOptions<IndexOptions>(block); }

Config IndexOptions::ToConfig() const { return WriteOptions(*this); }

double IndexOptions::Resolution(const GeoMap& map) const {
  return std::max(map.meters_per_pixel() / upsample, min_resolution_m);
}

std::vector<IndexOptions> IndexOptions::Levels(const GeoMap& map) const {
  std::vector<IndexOptions> levels = {*this};
  if (fine_upsample > 0) {
    IndexOptions fine = *this;
    fine.upsample = fine_upsample;
    fine.fine_upsample = 0;
    if (fine.Resolution(map) < Resolution(map)) levels.push_back(fine);
  }
  return levels;
}

IndexEstimate PatchIndex::Estimate(const GeoMap& map, const IndexOptions& options,
                                   const Detector& detector, int samples,
                                   GlobalDescriptor* retriever) {
  ThrowIfInvalid(options);
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  FeatureCells cells =
      MakeCells(map, patches, detector.ContextPx(), detector.Norm(), options.local_descriptors);
  std::vector<std::size_t> with_data;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (map.MayHaveData(cells.Window(i))) with_data.push_back(i);
  }
  IndexEstimate estimate;
  estimate.patches = patches.size();
  estimate.cells = cells.size();
  estimate.with_data = with_data.size();
  const std::vector<std::size_t> sampled = EvenlySpread(with_data, std::max(samples, 0));
  const std::size_t count = sampled.size();
  if (count == 0) return estimate;
  const IndexGeometry geometry(options.Resolution(map) / map.meters_per_pixel());
  double seconds = 0, bytes = 0;
  std::vector<cv::Mat> grays(count);
  for (std::size_t s = 0; s < count; ++s) {
    Timer timer;
    FeatureCells::Cell cell = cells.Detect(sampled[s], map, geometry, detector, &grays[s]);
    seconds += timer.Seconds();
    // As Save() writes them: a keypoint is 6 floats, the descriptors their compact bytes.
    bytes += cell.keypoints.size() * 6.0 * sizeof(float) + cell.descriptors.bytes();
    cells.Set(sampled[s], std::move(cell));
  }
  estimate.sampled = static_cast<int>(count);
  // Grid cells are detected in parallel, a cell per patch one at a time (Build()).
  const int threads = std::max(1, cv::getNumThreads());
  const bool grid = cells.layout() == FeatureCells::Layout::kGrid;
  estimate.seconds = seconds / count * with_data.size() / (grid ? threads : 1);
  estimate.bytes = bytes / count * with_data.size();
  if (retriever == nullptr) return estimate;
  // A patch gathers about a cell's features (a grid cell is a patch's side): each sampled cell
  // described as a patch, by the retriever trained on the sampled cells alone.
  std::vector<Features> features;
  for (std::size_t i : sampled) features.push_back(cells.CellFeatures(i));
  try {
    if (retriever->NeedsTraining()) retriever->Train(features, options.seed);
  } catch (const std::invalid_argument&) {
    return estimate;  // too few features in the sample to train on: no figure
  }
  Timer timer;
  for (std::size_t s = 0; s < count; ++s) retriever->Describe(grays[s], features[s]);
  const double patches_with_data =
      static_cast<double>(patches.size()) * with_data.size() / cells.size();
  estimate.describe_seconds = timer.Seconds() / count * patches_with_data /
                              (retriever->ConcurrentDescribe() ? threads : 1);
  return estimate;
}

namespace {

// The map as an index is keyed by it: a file by its canonical path, so that a run from another
// folder, or through a link, finds the index built for it (a 1,000 km2 index takes half an hour
// to build again); a GDAL virtual path or a mosaic's label as given.
std::string MapKey(const std::string& path) {
  std::error_code error;
  if (path.rfind("/vsi", 0) != 0 && std::filesystem::is_regular_file(path, error)) {
    const std::filesystem::path canonical = std::filesystem::canonical(path, error);
    if (!error) return canonical.string();
  }
  return path;
}

}  // namespace

std::string PatchIndex::Signature(const GeoMap& map, const IndexOptions& options,
                                  const std::string& detector_yaml,
                                  const std::string& retriever_yaml, int feature_context_px) {
  std::ostringstream out;
  out << std::setprecision(17);
  out << "format: " << kFormatVersion << "\n";
  out << "map: " << MapKey(map.path()) << "\n";
  out << "map_size: " << map.width() << " x " << map.height() << "\n";
  out << "geotransform: " << Join(map.geo_transform().gdal(), " ") << "\n";
  out << "crs: " << map.crs().Name() << " " << map.crs().Authority() << "\n";
  out << "tiling: " << options.tiling.size << " " << options.tiling.stride << " "
      << options.tiling.UnitName() << "\n";
  out << "min_resolution_m: " << options.min_resolution_m << "\n";
  out << "upsample: " << options.upsample << "\n";
  out << "seed: " << options.seed << "\n";
  out << "descriptor_dims: " << options.descriptor_dims << " from " << options.reduction_samples
      << " whiten: " << options.whiten << "\n";
  out << "feature_context_px: " << feature_context_px << "\n";
  out << "local_descriptors: " << NameOf(options.local_descriptors, kDescriptorPrecisionNames)
      << "\n";
  out << "detector:\n" << detector_yaml << "retriever:\n" << retriever_yaml;
  return out.str();
}

PatchIndex PatchIndex::Start(const GeoMap& map, const IndexOptions& options,
                             const Detector& detector, const std::string& signature) {
  ThrowIfInvalid(options);
  PatchIndex index;
  index.signature_ = signature;
  index.resolution_m_ = options.Resolution(map);
  index.geometry_ = IndexGeometry(index.resolution_m_ / map.meters_per_pixel());
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  GLVL_CHECK_ARG(options.max_patches == 0 ||
                     patches.size() <= static_cast<std::size_t>(options.max_patches),
                 "map '" << map.path() << "' (" << map.width() << " x " << map.height() << " px at "
                         << std::round(map.meters_per_pixel() * 1000) / 1000
                         << " m/px) would be cut into "
                         << patches.size() << " patches of " << options.tiling.size << " "
                         << options.tiling.UnitName() << " every " << options.tiling.stride << " "
                         << options.tiling.UnitName() << ", more than index.max_patches = "
                         << options.max_patches
                         << ": raise it (0: no limit), use a coarser index.tiling, or crop the "
                            "map");
  index.cells_ =
      MakeCells(map, patches, detector.ContextPx(), detector.Norm(), options.local_descriptors);
  index.cells_.SpillBeyond(static_cast<std::size_t>(options.build_memory_mb) << 20);
  index.entries_.resize(patches.size());
  for (std::size_t i = 0; i < patches.size(); ++i) index.entries_[i].patch = patches[i];
  return index;
}

void PatchIndex::DescribePatch(std::size_t i, const cv::Mat& gray,
                               const GlobalDescriptor& retriever) {
  entries_[i].empty = NoData(cells_, i, entries_[i].patch.window);
  if (!entries_[i].empty) {
    descriptors_.Put(i, retriever.Describe(gray, PatchFeatures(static_cast<int>(i))));
  }
}

void PatchIndex::DescribePatches(const GeoMap& map, const GlobalDescriptor& retriever,
                                 const ProgressCallback& progress) {
  std::mutex mutex;
  std::size_t done = 0;
  const auto describe = [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      const Entry& entry = entries_[r];
      cv::Mat descriptor;
      if (!entry.empty) {
        const cv::Rect& window = entry.patch.window;
        descriptor = retriever.Describe(
            retriever.DescribesPixels() ? map.Read(window, geometry_.ReadSize(window)).Gray()
                                        : cv::Mat(),
            PatchFeatures(r));
      }
      std::lock_guard<std::mutex> lock(mutex);
      descriptors_.Put(r, descriptor);
      if (progress) progress(++done, entries_.size());
    }
  };
  const cv::Range all(0, static_cast<int>(entries_.size()));
  if (retriever.ConcurrentDescribe()) {
    cv::parallel_for_(all, describe);
  } else {
    describe(all);
  }
}

void PatchIndex::Finish(const GeoMap& map, const IndexOptions& options,
                        GlobalDescriptor* retriever, bool described,
                        const ProgressCallback& progress) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    entries_[i].empty = NoData(cells_, i, entries_[i].patch.window);
  }
  if (retriever->NeedsTraining()) {
    retriever->Train(TrainingFeatures(cells_, kTrainingCells), options.seed);
  }
  if (!described) DescribePatches(map, *retriever, progress);
  // The descriptors are kept whole (compact) as they came; a region's are then reduced
  // (IndexOptions::descriptor_dims) by a reduction learned from a sample of them.
  descriptors_.Finish(LearnReduction(options, entries_, descriptors_));
}

std::pair<std::size_t, std::size_t> PatchIndex::ShardCells(std::size_t cells, int shard,
                                                           int count) {
  GLVL_CHECK_ARG(count >= 1 && shard >= 0 && shard < count,
                 "shard " << shard << " of " << count << ": must be 0 .. count - 1, count >= 1");
  return {cells * shard / count, cells * (shard + 1) / count};
}

void PatchIndex::BuildShard(const GeoMap& map, const IndexOptions& options,
                            const Detector& detector, const std::string& signature, int shard,
                            int count, const std::string& path, const ProgressCallback& progress) {
  Timer timer;
  PatchIndex index = Start(map, options, detector, signature);
  FeatureCells& cells = index.cells_;
  // Named, not bound (C++17 lambdas cannot capture structured bindings; clang refuses).
  const std::pair<std::size_t, std::size_t> range = ShardCells(cells.size(), shard, count);
  const std::size_t begin = range.first, end = range.second;
  DetectCells(map, index.geometry_, detector, begin, end, &cells,
              [&](std::size_t, const cv::Mat&, std::size_t done) {
                if (progress) progress(done, end - begin);
              });
  BinaryWriter out(path);
  out.WriteString(kShardMagic);
  out.WriteU32(kFormatVersion);
  out.WriteString(signature);
  out.WriteI32(shard);
  out.WriteI32(count);
  out.WriteF64(timer.Seconds());
  cells.SaveRange(&out, begin, end);
  out.Close();
}

PatchIndex PatchIndex::Merge(const GeoMap& map, const IndexOptions& options,
                             const Detector& detector, GlobalDescriptor* retriever,
                             const std::string& signature, const std::vector<std::string>& shards,
                             const ProgressCallback& progress) {
  Timer timer;
  GLVL_CHECK_ARG(!shards.empty(), "merge: no shard files given");
  PatchIndex index = Start(map, options, detector, signature);
  index.descriptors_ =
      PatchDescriptors(index.entries_.size(), "retriever '" + retriever->Name() + "'");
  std::vector<std::string> seen;
  double shard_seconds = 0;
  for (std::size_t read = 0; read < shards.size(); ++read) {
    const std::string& path = shards[read];
    BinaryReader in(path);
    GLVL_CHECK_IO(in.ReadString() == kShardMagic, "'" << path << "' is not a glvl index shard");
    const std::uint32_t version = in.ReadU32();
    GLVL_CHECK_IO(version == kFormatVersion, "shard '" << path << "' has format version "
                                                       << version << ", this glvl reads "
                                                       << kFormatVersion << "; build it again");
    const std::string shard_signature = in.ReadString();
    GLVL_CHECK_ARG(shard_signature == signature,
                   "shard '" << path << "' was built for another map or configuration: "
                             << FirstDifference(shard_signature, signature));
    const int shard = in.ReadI32(), count = in.ReadI32();
    GLVL_CHECK_IO(count == static_cast<int>(shards.size()) && shard >= 0 && shard < count,
                  "shard '" << path << "' is shard " << shard << " of " << count << ", but "
                            << shards.size() << " shard files were given");
    if (seen.empty()) seen.resize(count);
    GLVL_CHECK_ARG(seen[shard].empty(), "shards '" << seen[shard] << "' and '" << path
                                                   << "' are both shard " << shard);
    seen[shard] = path;
    shard_seconds += in.ReadF64();
    const auto [begin, end] = ShardCells(index.cells_.size(), shard, count);
    index.cells_.LoadRange(&in, begin, end, "shard '" + path + "'");
    GLVL_CHECK_IO(in.AtEnd(), "shard '" << path << "' has trailing data; it is corrupt");
    if (progress) progress(read + 1, shards.size());
  }
  index.Finish(map, options, retriever, false, progress);
  index.build_seconds_ = shard_seconds + timer.Seconds();
  return index;
}

PatchIndex PatchIndex::Build(const GeoMap& map, const IndexOptions& options,
                             const Detector& detector, GlobalDescriptor* retriever,
                             const std::string& signature, const ProgressCallback& progress) {
  Timer timer;
  PatchIndex index = Start(map, options, detector, signature);
  FeatureCells& cells = index.cells_;
  index.descriptors_ =
      PatchDescriptors(index.entries_.size(), "retriever '" + retriever->Name() + "'");
  // With a cell per patch and a retriever that does not learn, each patch is described as soon as
  // it is read (a learned detector and retriever then share one forward pass); else in a second
  // pass, after Train().
  const bool describe_as_read =
      cells.layout() == FeatureCells::Layout::kPatches && !retriever->NeedsTraining();
  DetectCells(map, index.geometry_, detector, 0, cells.size(), &cells,
              [&](std::size_t i, const cv::Mat& gray, std::size_t done) {
                if (describe_as_read) index.DescribePatch(i, gray, *retriever);
                if (progress) progress(done, cells.size());
              });
  index.Finish(map, options, retriever, describe_as_read, progress);
  index.build_seconds_ = timer.Seconds();
  return index;
}

Features PatchIndex::PatchFeatures(int patch) const {
  GLVL_CHECK_ARG(patch >= 0 && patch < static_cast<int>(entries_.size()),
                 "PatchFeatures: patch " << patch << " of " << entries_.size());
  return cells_.layout() == FeatureCells::Layout::kPatches
             ? cells_.CellFeatures(patch)
             : cells_.Gather(entries_[patch].patch.window);
}

void PatchIndex::Save(const std::string& path, const GlobalDescriptor& retriever) const {
  BinaryWriter out(path);
  out.WriteString(kMagic);
  out.WriteU32(kFormatVersion);
  out.WriteString(signature_);
  out.WriteF64(resolution_m_);
  out.WriteF64(geometry_.scale());
  out.WriteF64(build_seconds_);
  out.WriteI32(cells_.norm() == DescriptorNorm::kHamming ? 1 : 0);
  out.WriteI32(cells_.margin_px());  // 0: a cell per patch
  cells_.Save(&out);
  out.WriteI32(static_cast<int>(entries_.size()));
  descriptors_.Save(&out);
  retriever.Save(&out);
  out.Close();
}

PatchIndex PatchIndex::Load(const std::string& path, const GeoMap& map, const IndexOptions& options,
                            GlobalDescriptor* retriever, const std::string& signature) {
  BinaryReader in(path);
  const std::string magic = in.ReadString();
  GLVL_CHECK_IO(magic == kMagic, "'" << path << "' is not a glvl index file");
  const std::uint32_t version = in.ReadU32();
  GLVL_CHECK_IO(version == kFormatVersion, "index '" << path << "' has format version " << version
                                                     << ", this glvl reads version "
                                                     << kFormatVersion << "; rebuild it");
  PatchIndex index;
  index.signature_ = in.ReadString();
  GLVL_CHECK_ARG(index.signature_ == signature,
                 "index '" << path << "' was built for another map or configuration: "
                           << FirstDifference(index.signature_, signature)
                           << "; rebuild it (a Localizer given this path rebuilds and replaces "
                              "it)");
  index.resolution_m_ = in.ReadF64();
  const double scale = in.ReadF64();
  index.build_seconds_ = in.ReadF64();
  GLVL_CHECK_IO(std::isfinite(index.resolution_m_) && index.resolution_m_ > 0 &&
                    std::isfinite(scale) && scale > 0,
                "index '" << path << "' is corrupt (resolution " << index.resolution_m_
                          << " m/px, scale " << scale << ")");
  index.geometry_ = IndexGeometry(scale);
  const DescriptorNorm norm = in.ReadI32() != 0 ? DescriptorNorm::kHamming : DescriptorNorm::kL2;
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  const int margin_px = in.ReadI32();
  GLVL_CHECK_IO(margin_px >= 0, "index '" << path << "' is corrupt (feature cells' margin "
                                          << margin_px << " px)");
  index.cells_ = MakeCells(map, patches, margin_px, norm, options.local_descriptors);
  index.cells_.Load(&in, "index '" + path + "'", path);  // features read on demand
  const int count = in.ReadI32();
  GLVL_CHECK_IO(count == static_cast<int>(patches.size()), "index '" << path << "' has " << count
                                                                     << " patches, the tiling "
                                                                     << patches.size());
  for (int i = 0; i < count; ++i) {
    Entry entry;
    entry.patch = patches[i];
    entry.empty = NoData(index.cells_, i, entry.patch.window);
    index.entries_.push_back(std::move(entry));
  }
  index.descriptors_ = PatchDescriptors(patches.size(), "index '" + path + "'");
  index.descriptors_.Load(&in, path);
  retriever->Load(&in);
  GLVL_CHECK_IO(in.AtEnd(), "index '" << path << "' has trailing data; it is corrupt");
  return index;
}

std::vector<Candidate> PatchIndex::TopK(const cv::Mat& descriptor, int k,
                                        const std::vector<char>& allowed) const {
  GLVL_CHECK_ARG(allowed.empty() || allowed.size() == entries_.size(),
                 "TopK: " << allowed.size() << " flags for " << entries_.size() << " patches");
  std::vector<int> patches;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (!entries_[i].empty && (allowed.empty() || allowed[i])) {
      patches.push_back(static_cast<int>(i));
    }
  }
  if (descriptor.empty() || descriptors_.empty()) {
    std::vector<Candidate> candidates;
    for (int i : patches) candidates.push_back({i, 0.0});
    return candidates;
  }
  return descriptors_.Rank(descriptor, patches, k);
}

}  // namespace glvl
