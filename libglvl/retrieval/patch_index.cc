#include "libglvl/retrieval/patch_index.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "libglvl/util/binary_io.h"
#include "libglvl/util/check.h"
#include "libglvl/util/timer.h"

namespace glvl {
namespace {

constexpr char kMagic[] = "GLVLINDX";
// 3: compact descriptors (CompactDescriptors); 2: descriptors as detected.
constexpr std::uint32_t kFormatVersion = 3;

cv::Mat KeypointsToMat(const std::vector<cv::KeyPoint>& keypoints) {
  cv::Mat mat(static_cast<int>(keypoints.size()), 6, CV_32F);
  for (int i = 0; i < mat.rows; ++i) {
    const cv::KeyPoint& k = keypoints[i];
    float* row = mat.ptr<float>(i);
    row[0] = k.pt.x, row[1] = k.pt.y, row[2] = k.size, row[3] = k.angle, row[4] = k.response;
    row[5] = static_cast<float>(k.octave);
  }
  return mat;
}

std::vector<cv::KeyPoint> MatToKeypoints(const cv::Mat& mat) {
  std::vector<cv::KeyPoint> keypoints(mat.rows);
  for (int i = 0; i < mat.rows; ++i) {
    const float* row = mat.ptr<float>(i);
    keypoints[i] =
        cv::KeyPoint(row[0], row[1], row[2], row[3], row[4], cv::saturate_cast<int>(row[5]));
  }
  return keypoints;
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

// Reads `patch` at `scale` map pixels per read pixel and detects its features (off the edge of its
// valid area, where the mask boundary makes corners): false, with `*features` empty, for a patch
// without map data. A patch GDAL knows to be empty (a sparse GeoTIFF's unwritten blocks) is not
// read at all.
bool ReadPatch(const GeoMap& map, const Patch& patch, const IndexGeometry& geometry,
               const Detector& detector, cv::Mat* gray, Features* features) {
  MapPatch pixels;
  bool has_data = map.MayHaveData(patch.window);
  if (has_data) {
    pixels = map.Read(patch.window, geometry.ReadSize(patch.window));
    has_data = cv::countNonZero(pixels.mask) > 0;
  }
  if (!has_data) {
    *features = Features();
    features->norm = detector.Norm();
    features->descriptors = cv::Mat(0, 0, DescriptorType(detector.Norm()));
    return false;
  }
  *gray = pixels.Gray();
  cv::Mat mask;
  cv::erode(pixels.mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
  *features = detector.Detect(*gray, mask);
  return true;
}

// The entries' global descriptors as the rows of one matrix, for TopK(): zeros for an entry
// without one; empty when none has one (an exhaustive retriever). Descriptors of different
// lengths (a damaged file, a retriever that changes its mind) throw std::runtime_error naming
// `where` and the patches.
cv::Mat StackDescriptors(const std::vector<PatchIndex::Entry>& entries,
                         const std::string& where) {
  cv::Mat stacked;
  int first = -1;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const cv::Mat& descriptor = entries[i].descriptor;
    if (descriptor.empty()) continue;
    if (stacked.empty()) {
      first = static_cast<int>(i);
      stacked = cv::Mat::zeros(static_cast<int>(entries.size()), descriptor.cols, CV_32F);
    }
    GLVL_CHECK_IO(descriptor.rows == 1 && descriptor.cols == stacked.cols &&
                      descriptor.type() == CV_32F,
                  where << ": patch " << i << " has a global descriptor of " << descriptor.rows
                        << " x " << descriptor.cols << " values, patch " << first << " one of "
                        << stacked.cols << " floats");
    descriptor.copyTo(stacked.row(static_cast<int>(i)));
  }
  return stacked;
}

// One entry of an index file, checked against what Save() writes: keypoints N x 6 floats, N
// descriptors of the norm's type, a global descriptor 1 x D floats or none, all finite. `where`
// ("index 'x.idx': patch 3") prefixes the refusal.
PatchIndex::Entry ReadEntry(BinaryReader* in, const Patch& patch, DescriptorNorm norm,
                            const std::string& where) {
  PatchIndex::Entry entry;
  entry.patch = patch;
  entry.empty = in->ReadI32() != 0;
  const cv::Mat keypoints = in->ReadMat();
  entry.descriptors = CompactDescriptors::Load(in, norm, where);
  cv::Mat descriptor = in->ReadMat();
  const auto finite = [](const cv::Mat& mat) {
    return mat.empty() || mat.depth() != CV_32F || cv::checkRange(mat);
  };
  GLVL_CHECK_IO((keypoints.rows == 0 || (keypoints.cols == 6 && keypoints.type() == CV_32F)) &&
                    entry.descriptors.rows() == keypoints.rows &&
                    (descriptor.empty() || (descriptor.rows == 1 && descriptor.type() == CV_32F)) &&
                    finite(keypoints) && finite(descriptor),
                where << " is corrupt (" << keypoints.rows << " x " << keypoints.cols
                      << " keypoint values, " << entry.descriptors.rows() << " descriptors, a "
                      << descriptor.rows << " x " << descriptor.cols << " global descriptor)");
  entry.keypoints = MatToKeypoints(keypoints);
  entry.descriptor = std::move(descriptor);
  return entry;
}

}  // namespace

bool IndexOptions::IsValid(std::string* error) const {
  if (!tiling.IsValid(error)) return false;
  if (!(upsample >= 1)) {
    *error = GLVL_MESSAGE("IndexOptions.upsample = " << upsample << ", must be >= 1");
    return false;
  }
  if (!(fine_upsample == 0 || fine_upsample > upsample)) {
    *error = GLVL_MESSAGE("IndexOptions.fine_upsample = " << fine_upsample
                                                          << ", must be 0 (none) or > upsample ("
                                                          << upsample << ")");
    return false;
  }
  if (max_patches < 0) {
    *error = GLVL_MESSAGE("IndexOptions.max_patches = " << max_patches
                                                        << ", must be >= 0 (0: no limit)");
    return false;
  }
  if (fine_frame_px <= 0) {
    *error = GLVL_MESSAGE("IndexOptions.fine_frame_px = " << fine_frame_px << ", must be > 0");
    return false;
  }
  if (!(min_resolution_m > 0)) {
    *error =
        GLVL_MESSAGE("IndexOptions.min_resolution_m = " << min_resolution_m << ", must be > 0");
    return false;
  }
  return true;
}

IndexOptions IndexOptions::FromConfig(Config& block) {
  IndexOptions options;
  Config tiling = block.Block("tiling");
  options.tiling = TilingOptions::FromConfig(tiling);
  block.Read("min_resolution_m", &options.min_resolution_m);
  block.Read("upsample", &options.upsample);
  block.Read("fine_upsample", &options.fine_upsample);
  block.Read("fine_frame_px", &options.fine_frame_px);
  block.Read("seed", &options.seed);
  block.Read("max_patches", &options.max_patches);
  block.CheckNoUnknownKeys();
  ThrowIfInvalid(options, block.Where());
  return options;
}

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
                                   const Detector& detector, int samples) {
  ThrowIfInvalid(options);
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  std::vector<std::size_t> with_data;
  for (std::size_t i = 0; i < patches.size(); ++i) {
    if (map.MayHaveData(patches[i].window)) with_data.push_back(i);
  }
  IndexEstimate estimate;
  estimate.patches = patches.size();
  estimate.with_data = with_data.size();
  const std::size_t count = std::min<std::size_t>(std::max(samples, 0), with_data.size());
  if (count == 0) return estimate;
  const IndexGeometry geometry(options.Resolution(map) / map.meters_per_pixel());
  double seconds = 0, bytes = 0;
  for (std::size_t s = 0; s < count; ++s) {
    // Evenly spread: the middle of each of `count` equal runs of the patches with data.
    const Patch& patch = patches[with_data[(2 * s + 1) * with_data.size() / (2 * count)]];
    Timer timer;
    cv::Mat gray;
    Features features;
    ReadPatch(map, patch, geometry, detector, &gray, &features);
    seconds += timer.Seconds();
    // As Save() writes them: a keypoint is 6 floats, the descriptors their compact bytes.
    bytes += features.size() * 6.0 * sizeof(float) +
             CompactDescriptors(features.descriptors, features.norm).bytes();
  }
  estimate.sampled = static_cast<int>(count);
  estimate.seconds = seconds / count * with_data.size();
  estimate.bytes = bytes / count * with_data.size();
  return estimate;
}

std::string PatchIndex::Signature(const GeoMap& map, const IndexOptions& options,
                                  const std::string& detector_yaml,
                                  const std::string& retriever_yaml) {
  std::ostringstream out;
  out << std::setprecision(17);
  out << "format: " << kFormatVersion << "\n";
  out << "map: " << map.path() << "\n";
  out << "map_size: " << map.width() << " x " << map.height() << "\n";
  out << "geotransform: " << Join(map.geo_transform().gdal(), " ") << "\n";
  out << "crs: " << map.crs().Name() << " " << map.crs().Authority() << "\n";
  out << "tiling: " << options.tiling.size << " " << options.tiling.stride << " "
      << options.tiling.unit << "\n";
  out << "min_resolution_m: " << options.min_resolution_m << "\n";
  out << "upsample: " << options.upsample << "\n";
  out << "seed: " << options.seed << "\n";
  out << "detector:\n" << detector_yaml << "retriever:\n" << retriever_yaml;
  return out.str();
}

PatchIndex PatchIndex::Build(const GeoMap& map, const IndexOptions& options,
                             const Detector& detector, GlobalDescriptor* retriever,
                             const std::string& signature, const ProgressCallback& progress) {
  ThrowIfInvalid(options);
  Timer timer;
  PatchIndex index;
  index.signature_ = signature;
  index.resolution_m_ = options.Resolution(map);
  index.geometry_ = IndexGeometry(index.resolution_m_ / map.meters_per_pixel());
  index.norm_ = detector.Norm();
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  GLVL_CHECK_ARG(options.max_patches == 0 ||
                     patches.size() <= static_cast<std::size_t>(options.max_patches),
                 "map '" << map.path() << "' (" << map.width() << " x " << map.height() << " px at "
                         << std::round(map.meters_per_pixel() * 1000) / 1000
                         << " m/px) would be cut into "
                         << patches.size() << " patches of " << options.tiling.size << " "
                         << options.tiling.unit << " every " << options.tiling.stride << " "
                         << options.tiling.unit << ", more than index.max_patches = "
                         << options.max_patches
                         << ": raise it (0: no limit), use a coarser index.tiling, or crop the "
                            "map");
  // A retriever that learns from the map (VLAD) describes in a second pass, after Train(); the
  // patches' pixels are kept for it only when it describes pixels. Otherwise each patch is
  // described as soon as it is read, so the build holds no map pixels beyond the patch at hand,
  // only the features that the index keeps anyway.
  const bool two_passes = retriever->NeedsTraining();
  const bool keep_pixels = two_passes && retriever->DescribesPixels();
  std::vector<cv::Mat> grays(keep_pixels ? patches.size() : 0);
  std::vector<Features> features(patches.size());
  const std::size_t total = patches.size() * (two_passes ? 2 : 1);
  for (std::size_t i = 0; i < patches.size(); ++i) {
    Entry entry;
    entry.patch = patches[i];
    cv::Mat gray;
    entry.empty = !ReadPatch(map, patches[i], index.geometry_, detector, &gray, &features[i]);
    if (!entry.empty && !two_passes) entry.descriptor = retriever->Describe(gray, features[i]);
    if (keep_pixels) grays[i] = std::move(gray);
    index.entries_.push_back(std::move(entry));
    if (progress) progress(i + 1, total);
  }
  if (two_passes) {
    retriever->Train(features, options.seed);
    for (std::size_t i = 0; i < patches.size(); ++i) {
      Entry& entry = index.entries_[i];
      if (!entry.empty) {
        entry.descriptor = retriever->Describe(keep_pixels ? grays[i] : cv::Mat(), features[i]);
      }
      if (progress) progress(patches.size() + i + 1, total);
    }
  }
  for (std::size_t i = 0; i < patches.size(); ++i) {
    Entry& entry = index.entries_[i];
    index.geometry_.ToMapPixels(entry.patch.window, &features[i].keypoints);
    entry.keypoints = std::move(features[i].keypoints);
    entry.descriptors = CompactDescriptors(features[i].descriptors, detector.Norm());
    features[i] = Features();
  }
  index.descriptors_ = StackDescriptors(index.entries_, "retriever '" + retriever->Name() + "'");
  index.build_seconds_ = timer.Seconds();
  return index;
}

void PatchIndex::Save(const std::string& path, const GlobalDescriptor& retriever) const {
  BinaryWriter out(path);
  out.WriteString(kMagic);
  out.WriteU32(kFormatVersion);
  out.WriteString(signature_);
  out.WriteF64(resolution_m_);
  out.WriteF64(geometry_.scale());
  out.WriteF64(build_seconds_);
  out.WriteI32(norm_ == DescriptorNorm::kHamming ? 1 : 0);
  out.WriteI32(static_cast<int>(entries_.size()));
  for (const Entry& entry : entries_) {
    out.WriteI32(entry.empty ? 1 : 0);
    out.WriteMat(KeypointsToMat(entry.keypoints));
    entry.descriptors.Save(&out);
    out.WriteMat(entry.descriptor);
  }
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
  index.norm_ = in.ReadI32() != 0 ? DescriptorNorm::kHamming : DescriptorNorm::kL2;
  const std::vector<Patch> patches = TileMap(map, options.tiling);
  const int count = in.ReadI32();
  GLVL_CHECK_IO(count == static_cast<int>(patches.size()), "index '" << path << "' has " << count
                                                                     << " patches, the tiling "
                                                                     << patches.size());
  for (int i = 0; i < count; ++i) {
    index.entries_.push_back(ReadEntry(&in, patches[i], index.norm_,
                                       GLVL_MESSAGE("index '" << path << "': patch " << i)));
  }
  retriever->Load(&in);
  GLVL_CHECK_IO(in.AtEnd(), "index '" << path << "' has trailing data; it is corrupt");
  index.descriptors_ = StackDescriptors(index.entries_, "index '" + path + "' is corrupt");
  return index;
}

Features PatchIndex::PatchFeatures(int patch) const {
  GLVL_CHECK_ARG(patch >= 0 && patch < static_cast<int>(entries_.size()),
                 "PatchFeatures: patch " << patch << " of " << entries_.size());
  const Entry& entry = entries_[patch];
  Features features;
  features.keypoints = entry.keypoints;
  features.descriptors = entry.descriptors.Decode();
  features.norm = norm_;
  features.extent = WindowExtent(entry.patch.window);
  return features;
}

std::vector<Candidate> PatchIndex::TopK(const cv::Mat& descriptor, int k,
                                        const std::vector<char>& allowed) const {
  GLVL_CHECK_ARG(allowed.empty() || allowed.size() == entries_.size(),
                 "TopK: " << allowed.size() << " flags for " << entries_.size() << " patches");
  const auto candidate = [&](std::size_t i) {
    return !entries_[i].empty && (allowed.empty() || allowed[i]);
  };
  std::vector<Candidate> candidates;
  if (descriptor.empty() || descriptors_.empty()) {
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (candidate(i)) candidates.push_back({static_cast<int>(i), 0.0});
    }
    return candidates;
  }
  GLVL_CHECK_ARG(
      descriptor.type() == CV_32F && descriptor.rows == 1 && descriptor.cols == descriptors_.cols,
      "global descriptor of " << descriptor.cols << " values, the index has " << descriptors_.cols);
  const cv::Mat scores = descriptors_ * descriptor.t();
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (candidate(i)) {
      candidates.push_back({static_cast<int>(i), scores.at<float>(static_cast<int>(i))});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  if (k > 0 && static_cast<int>(candidates.size()) > k) candidates.resize(k);
  return candidates;
}

}  // namespace glvl
