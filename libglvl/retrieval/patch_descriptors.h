// PatchDescriptors: the global descriptors of an index's patches, and their ranking against a
// frame's (PatchIndex::TopK).
//
// Each patch's descriptor, as its retriever gave it (its "whole" descriptor), is kept compact
// (CompactDescriptors: a byte per value, within 1/510 of the row's range). An index ranks by them,
// decoded (and normalised again), in memory. A region's index (IndexOptions::descriptor_dims)
// keeps them reduced instead (DescriptorReduction, 1,024 values) and encoded by a FAISS index
// made from IndexOptions::descriptor_index (an index_factory string; a flat-codes index: "PQ128",
// product quantization with 128 bytes a patch, the default, or "SQ8", a byte a value): 128 bytes
// a patch instead of VLAD's 32 KB. A frame is ranked by FAISS's search over the encoded rows (or,
// with a prior's few patches, by its distance computer over those alone), and the best
// kShortlist are ranked again by their whole descriptors, which a loaded index reads from its
// file for those patches alone: the re-ranking of FAISS's IndexRefine, with the whole
// descriptors left on disk (IndexRefineFlat would hold them all in memory, 1.4 GB at 1,000 km2).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "libglvl/feature/compact_descriptors.h"
#include "libglvl/retrieval/descriptor_reduction.h"
#include "libglvl/util/binary_io.h"

namespace faiss {
struct IndexFlatCodes;
}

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
  // Patches a descriptor index is trained on, at most: 64 a centroid of 8-bit product codes.
  static constexpr std::size_t kTrainingPatches = 16384;

  // Throws std::invalid_argument, naming index.descriptor_index, when `description` is not one
  // of the FAISS indexes glvl keeps for rows of `dims` values (Finish() would): PQ<M>[x<bits>],
  // SQ4, SQ6, SQ8, SQfp16 or Flat, each a code a patch (faiss::IndexFlatCodes).
  static void CheckDescriptorIndex(int dims, const std::string& description);

  PatchDescriptors() = default;
  // For `patches` patches; `where` names the retriever or file in errors.
  PatchDescriptors(std::size_t patches, std::string where);

  // Patch i's whole descriptor: a CV_32F row, every one as long as the first; an empty one (a
  // hole, an exhaustive retriever) stays empty.
  void Put(std::size_t i, const cv::Mat& descriptor);
  // Called once, after the last Put(): ranks by `reduction` (when it is not empty) or by the whole
  // descriptors. With a reduction, the reduced rows are encoded by a FAISS index made from
  // `descriptor_index` (an index_factory string for a flat-codes index, IndexOptions), trained on
  // the reduced descriptors of the `training` patches (those without a descriptor skipped);
  // std::invalid_argument when FAISS cannot make it for the reduction's length.
  void Finish(DescriptorReduction reduction, const std::string& descriptor_index = "",
              const std::vector<std::size_t>& training = {});

  // True when no patch has a descriptor (an exhaustive retriever).
  bool empty() const { return ranked_.empty() && !reduced_; }
  // The length of the whole descriptors (0 when empty()).
  int dims() const { return dims_; }
  const DescriptorReduction& reduction() const { return reduction_; }
  // The row patch i is ranked by (its whole descriptor decoded, a view; or reduced, as FAISS
  // reconstructs it from its code, in a new row); empty for a patch without one.
  cv::Mat Ranked(std::size_t i) const;
  // Patch i's whole descriptor, decoded and L2-normalised again (read from the file for a loaded
  // index).
  cv::Mat Whole(std::size_t i) const;
  // Bytes held in memory for ranking (a FAISS index: its codes and trained values) and
  // for the whole descriptors.
  std::size_t bytes() const;

  // `patches` ranked for `query`, best first, the first `k` of them (k <= 0: all). `query` is a
  // whole descriptor (reduced here when ranking reduced) or a Ranked() row (then ranked by the
  // reduced rows alone). With a reduction, the best kShortlist (or k, when more) are scored by
  // their whole descriptors and come first; any others follow with their reduced scores.
  std::vector<Candidate> Rank(const cv::Mat& query, const std::vector<int>& patches, int k) const;

  // Saved after the patches: the whole descriptors (each a compact row), the reduction and, with
  // one, the FAISS index of the reduced rows as its kind (the index_factory string), what its
  // training taught it (PQ's centroids, SQ's ranges) and the patches' codes: not FAISS's own
  // serialization, whose reader allocates whatever sizes a corrupt file states. Load() checks
  // all of it (a kind glvl does not keep, or values and codes not of the sizes that kind has for
  // the reduction's length and the patches' count, is corrupt), makes the index again from its
  // kind, and for a reduced index keeps the whole descriptors in the file (`path`), to be read
  // when ranked.
  void Save(BinaryWriter* out) const;
  void Load(BinaryReader* in, const std::string& path);

 private:
  // ranked_ (or, with reduction_, reduced_) from the whole descriptors: decoded, normalised and
  // reduced; the FAISS index made from `descriptor_index` and trained on the `training` patches.
  void Decode(const std::string& descriptor_index, const std::vector<std::size_t>& training);
  // `patches` scored by their whole descriptors decoded, in memory (no reduction).
  std::vector<Candidate> Score(const cv::Mat& query, const std::vector<int>& patches) const;
  // The best `count` of `patches` by their reduced rows (FAISS) for `query` (a reduced row),
  // best first.
  std::vector<Candidate> Search(const cv::Mat& query, const std::vector<int>& patches,
                                std::size_t count) const;
  // The reduced rows of `patches`, a row each (zero for a patch without a descriptor).
  cv::Mat Reduce(const std::vector<std::size_t>& patches) const;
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
  // With one: a row per patch, of its output_dims(), encoded (immutable once made or loaded).
  std::shared_ptr<const faiss::IndexFlatCodes> reduced_;
  std::string descriptor_index_;            // reduced_'s kind, as index_factory takes it
  std::shared_ptr<const PositionalFile> file_;  // a loaded reduced index's whole descriptors:
  std::vector<std::pair<std::uintmax_t, std::uintmax_t>> spans_;  // offset and size per patch
};

}  // namespace glvl
