// PatchDescriptors: the global descriptors of an index's patches, and their ranking against a
// frame's (PatchIndex::TopK).
//
// Each patch's descriptor, as its retriever gave it (its "whole" descriptor), is kept compact
// (CompactDescriptors: a byte per value, within 1/510 of the row's range). An index ranks by them,
// decoded (and normalised again), in memory. A region's index (IndexOptions::descriptor_dims)
// keeps them reduced instead (DescriptorReduction, 1,024 values), compact too: 1 KB a patch instead
// of VLAD's 32 KB, scored without decoding (CompactDescriptors::Dot). A frame is ranked by the
// reduced ones, and the best kShortlist are ranked again by their whole descriptors, which a
// loaded index reads from its file for those patches alone. This is how FAISS's IndexRefineFlat
// re-ranks a compressed index's shortlist. On the benchmark's 1,000 km2 mosaic (1,936 mirrored
// copies of one map) 1,024 whitened components put the right patch in the top 5 for 18 to 20 of
// the 20 frames, where the whole descriptors alone rank 10% of the frames below 20 and 256
// components 25%.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "libglvl/feature/compact_descriptors.h"
#include "libglvl/retrieval/descriptor_reduction.h"
#include "libglvl/util/binary_io.h"

namespace glvl {

// One ranked patch.
struct Candidate {
  int patch = 0;     // index into PatchIndex::patches()
  double score = 0;  // cosine similarity; 0 for an exhaustive retriever
};

class PatchDescriptors {
 public:
  // Patches the reduced ranking passes on to be ranked by their whole descriptors.
  static constexpr int kShortlist = 100;

  PatchDescriptors() = default;
  // For `patches` patches; `where` names the retriever or file in errors.
  PatchDescriptors(std::size_t patches, std::string where);

  // Patch i's whole descriptor: a CV_32F row, every one as long as the first; an empty one (a
  // hole, an exhaustive retriever) stays empty.
  void Put(std::size_t i, const cv::Mat& descriptor);
  // Called once, after the last Put(): ranks by `reduction` (when it is not empty) or by the whole
  // descriptors.
  void Finish(DescriptorReduction reduction);

  // True when no patch has a descriptor (an exhaustive retriever).
  bool empty() const { return ranked_.empty() && reduced_.rows() == 0; }
  // The length of the whole descriptors (0 when empty()).
  int dims() const { return dims_; }
  const DescriptorReduction& reduction() const { return reduction_; }
  // The row patch i is ranked by (its whole descriptor decoded, a view; or reduced, decoded into
  // a new row); empty for a patch without one.
  cv::Mat Ranked(std::size_t i) const;
  // Patch i's whole descriptor, decoded and L2-normalised again (read from the file for a loaded
  // index).
  cv::Mat Whole(std::size_t i) const;
  // Bytes held in memory for ranking and for the whole descriptors.
  std::size_t bytes() const;

  // `patches` ranked for `query`, best first, the first `k` of them (k <= 0: all). `query` is a
  // whole descriptor (reduced here when ranking reduced) or a Ranked() row (then ranked by the
  // reduced rows alone). With a reduction, the best kShortlist (or k, when more) are scored by
  // their whole descriptors and come first; any others follow with their reduced scores.
  std::vector<Candidate> Rank(const cv::Mat& query, const std::vector<int>& patches, int k) const;

  // Saved after the patches: the whole descriptors (each a compact row), the reduction and, with
  // one, the reduced rows. Load() checks all of it, and for a reduced index keeps the whole
  // descriptors in the file (`path`), to be read when ranked.
  void Save(BinaryWriter* out) const;
  void Load(BinaryReader* in, const std::string& path);

 private:
  // ranked_ (or, with reduction_, reduced_) from the whole descriptors: decoded, normalised and
  // reduced.
  void Decode();
  // The ranking scores of `patches` for `query` (a Ranked() row's length).
  std::vector<Candidate> Score(const cv::Mat& query, const std::vector<int>& patches) const;
  // True when patch i has a whole descriptor.
  bool Has(std::size_t i) const;
  // Patch i's whole descriptor, compact: held, or read from the file (no rows: none).
  CompactDescriptors Compact(std::size_t i) const;

  std::size_t patches_ = 0;
  std::string where_;
  int dims_ = 0;
  std::size_t first_ = 0;                   // the first patch with a descriptor, for messages
  std::vector<CompactDescriptors> whole_;   // one row per patch (none for a hole), or empty
  DescriptorReduction reduction_;
  cv::Mat ranked_;                          // without a reduction: patches x dims, CV_32F
  CompactDescriptors reduced_;              // with one: patches x its output_dims()
  std::shared_ptr<const PositionalFile> file_;  // a loaded reduced index's whole descriptors:
  std::vector<std::pair<std::uintmax_t, std::uintmax_t>> spans_;  // offset and size per patch
};

}  // namespace glvl
