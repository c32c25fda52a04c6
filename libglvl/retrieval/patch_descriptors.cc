#include "libglvl/retrieval/patch_descriptors.h"

#include <algorithm>

#include "libglvl/util/check.h"

namespace glvl {
namespace {

// Best first; equal scores in patch order, so that a ranking never depends on the sort.
bool Better(const Candidate& a, const Candidate& b) {
  return a.score > b.score || (a.score == b.score && a.patch < b.patch);
}

// Sorts the first min(k, size) of `candidates` best first (all of them for k <= 0) and drops the
// rest.
void KeepBest(std::vector<Candidate>* candidates, int k) {
  const std::size_t size = candidates->size();
  const std::size_t keep = k > 0 ? std::min<std::size_t>(k, size) : size;
  std::partial_sort(candidates->begin(), candidates->begin() + keep, candidates->end(), Better);
  candidates->resize(keep);
}

// A compact row decoded and L2-normalised again (decoding moves its norm by up to 1e-3), so that
// dot products stay cosines.
cv::Mat DecodeUnit(const CompactDescriptors& row) {
  cv::Mat decoded = row.Decode();
  const double norm = cv::norm(decoded);
  if (norm > 0) decoded /= norm;
  return decoded;
}

}  // namespace

PatchDescriptors::PatchDescriptors(std::size_t patches, std::string where)
    : patches_(patches), where_(std::move(where)), whole_(patches) {}

void PatchDescriptors::Put(std::size_t i, const cv::Mat& descriptor) {
  GLVL_CHECK(i < patches_ && ranked_.empty());
  if (descriptor.empty()) return;
  if (dims_ == 0) dims_ = descriptor.cols, first_ = i;
  GLVL_CHECK_IO(descriptor.rows == 1 && descriptor.cols == dims_ && descriptor.type() == CV_32F,
                where_ << ": patch " << i << " has a global descriptor of " << descriptor.rows
                       << " x " << descriptor.cols << " values, patch " << first_ << " one of "
                       << dims_ << " floats");
  whole_[i] = CompactDescriptors(descriptor, DescriptorNorm::kL2);
}

void PatchDescriptors::Finish(DescriptorReduction reduction) {
  reduction_ = std::move(reduction);
  if (dims_ == 0) return;
  GLVL_CHECK(reduction_.empty() || reduction_.input_dims() == dims_);
  Decode();
}

void PatchDescriptors::Decode() {
  if (reduction_.empty()) {
    ranked_ = cv::Mat::zeros(static_cast<int>(patches_), dims_, CV_32F);
    for (std::size_t i = 0; i < patches_; ++i) {
      if (Has(i)) Whole(i).copyTo(ranked_.row(static_cast<int>(i)));
    }
    return;
  }
  // In batches, so that the projection is one matrix product per batch (a product per patch
  // reads the whole projection, 32 MB for VLAD's 8192 x 1024, once per patch) and only the
  // compact rows are held for all of them.
  constexpr std::size_t kBatch = 1024;
  reduced_ = CompactDescriptors();
  for (std::size_t first = 0; first < patches_; first += kBatch) {
    const std::size_t count = std::min(kBatch, patches_ - first);
    cv::Mat batch = cv::Mat::zeros(static_cast<int>(count), dims_, CV_32F);
    for (std::size_t i = 0; i < count; ++i) {
      if (Has(first + i)) Whole(first + i).copyTo(batch.row(static_cast<int>(i)));
    }
    reduced_.Append(CompactDescriptors(reduction_.Apply(batch), DescriptorNorm::kL2));
  }
}

bool PatchDescriptors::Has(std::size_t i) const {
  return file_ ? spans_[i].second > 0 : whole_[i].rows() > 0;
}

CompactDescriptors PatchDescriptors::Compact(std::size_t i) const {
  if (!file_) return whole_[i];
  if (spans_[i].second == 0) return CompactDescriptors(cv::Mat(), DescriptorNorm::kL2);
  BinaryReader in = file_->Reader(spans_[i].first, spans_[i].second);
  return CompactDescriptors::Load(&in, DescriptorNorm::kL2, where_);
}

cv::Mat PatchDescriptors::Ranked(std::size_t i) const {
  GLVL_CHECK(i < patches_);
  if (!Has(i)) return cv::Mat();
  if (reduction_.empty()) return ranked_.row(static_cast<int>(i));
  cv::Mat row(1, reduced_.cols(), CV_32F);
  reduced_.DecodeRow(static_cast<int>(i), row);
  return row;
}

cv::Mat PatchDescriptors::Whole(std::size_t i) const {
  GLVL_CHECK(i < patches_);
  return Has(i) ? DecodeUnit(Compact(i)) : cv::Mat();
}

std::size_t PatchDescriptors::bytes() const {
  std::size_t total = ranked_.total() * ranked_.elemSize() + reduced_.bytes();
  for (const CompactDescriptors& row : whole_) total += row.bytes();
  return total;
}

std::vector<Candidate> PatchDescriptors::Score(const cv::Mat& query,
                                               const std::vector<int>& patches) const {
  std::vector<Candidate> candidates(patches.size());
  if (reduction_.empty() && patches.size() * 2 > patches_) {  // most of them: one product
    const cv::Mat scores = ranked_ * query.t();
    for (std::size_t c = 0; c < patches.size(); ++c) {
      candidates[c] = {patches[c], scores.at<float>(patches[c])};
    }
    return candidates;
  }
  // A prior's few patches alone, so that a frame's time does not grow with the map; or every
  // reduced row, scored compact, in parallel.
  const CompactDescriptors::Query prepared =
      reduction_.empty() ? CompactDescriptors::Query() : reduced_.Prepare(query.ptr<float>());
  cv::parallel_for_(cv::Range(0, static_cast<int>(patches.size())), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      const int p = patches[c];
      candidates[c] = {p, reduction_.empty() ? static_cast<float>(ranked_.row(p).dot(query))
                                             : reduced_.Dot(p, prepared)};
    }
  }, 16);
  return candidates;
}

std::vector<Candidate> PatchDescriptors::Rank(const cv::Mat& query, const std::vector<int>& patches,
                                              int k) const {
  const int ranked_cols = reduction_.empty() ? dims_ : reduction_.output_dims();
  const bool whole_query = query.cols == dims_;
  GLVL_CHECK_ARG(query.type() == CV_32F && query.rows == 1 &&
                     (whole_query || query.cols == ranked_cols),
                 "global descriptor of " << query.cols << " values, the index has " << dims_
                                         << (reduction_.empty()
                                                 ? ""
                                                 : GLVL_MESSAGE(" (reduced to " << ranked_cols
                                                                                << ")")));
  const bool refine = !reduction_.empty() && whole_query;
  std::vector<Candidate> candidates = Score(refine ? reduction_.Apply(query) : query, patches);
  if (!refine) {
    KeepBest(&candidates, k);
    return candidates;
  }
  // The shortlist by the reduced scores, then by the whole descriptors.
  std::vector<Candidate> rest = candidates;
  KeepBest(&candidates, std::max(k, kShortlist));
  for (Candidate& c : candidates) {
    const cv::Mat whole = Whole(c.patch);  // none: a patch the retriever did not describe
    c.score = whole.empty() ? 0.0 : whole.dot(query);
  }
  KeepBest(&candidates, k);
  if (k > 0 && static_cast<int>(candidates.size()) >= k) return candidates;
  // k <= 0 (all), or fewer patches than k: the others after, by their reduced scores.
  std::vector<char> listed(patches_, 0);
  for (const Candidate& c : candidates) listed[c.patch] = 1;
  rest.erase(std::remove_if(rest.begin(), rest.end(),
                            [&](const Candidate& c) { return listed[c.patch] != 0; }),
             rest.end());
  KeepBest(&rest, k > 0 ? k - static_cast<int>(candidates.size()) : 0);
  candidates.insert(candidates.end(), rest.begin(), rest.end());
  return candidates;
}

void PatchDescriptors::Save(BinaryWriter* out) const {
  out->WriteI32(dims_);
  reduction_.Save(out);
  for (std::size_t i = 0; i < patches_; ++i) Compact(i).Save(out);  // held, or as the file has it
  if (!reduction_.empty()) reduced_.Save(out);
}

void PatchDescriptors::Load(BinaryReader* in, const std::string& path) {
  dims_ = in->ReadI32();
  GLVL_CHECK_IO(dims_ >= 0, where_ << ": global descriptors of " << dims_ << " values");
  reduction_ = DescriptorReduction::Load(in, where_);
  GLVL_CHECK_IO(reduction_.empty() || reduction_.input_dims() == dims_,
                where_ << ": its descriptor reduction takes " << reduction_.input_dims()
                       << " values, its global descriptors have " << dims_);
  const bool reduced = !reduction_.empty();
  if (reduced) {
    file_ = std::make_shared<const PositionalFile>(path);
    spans_.assign(patches_, {0, 0});
  }
  std::size_t described = 0;
  for (std::size_t i = 0; i < patches_; ++i) {
    const std::string where = where_ + ": patch " + std::to_string(i) + "'s global descriptor";
    const std::uintmax_t start = in->Position();
    CompactDescriptors row = CompactDescriptors::Load(in, DescriptorNorm::kL2, where);
    GLVL_CHECK_IO(row.rows() == 0 || (row.rows() == 1 && row.cols() == dims_),
                  where << " is corrupt (" << row.rows() << " x " << row.cols() << ", "
                        << dims_ << " values expected)");
    described += row.rows() > 0;
    if (!reduced) {
      whole_[i] = std::move(row);
    } else if (row.rows() > 0) {
      spans_[i] = {start, in->Position() - start};  // read again when ranked
    }
  }
  // Save() writes a length only with a descriptor to measure it by: a length without one would
  // size the ranking matrix by nothing the file holds.
  GLVL_CHECK_IO((dims_ > 0) == (described > 0),
                where_ << ": global descriptors of " << dims_ << " values, but " << described
                       << " of its " << patches_ << " patches have one; it is corrupt");
  if (!reduced) {
    if (dims_ > 0) Decode();
    return;
  }
  reduced_ = CompactDescriptors::Load(in, DescriptorNorm::kL2, where_);
  GLVL_CHECK_IO(reduced_.rows() == static_cast<int>(patches_) &&
                    reduced_.cols() == reduction_.output_dims(),
                where_ << ": its reduced global descriptors are corrupt (" << reduced_.rows()
                       << " x " << reduced_.cols() << " for " << patches_ << " patches of "
                       << reduction_.output_dims() << " values)");
}

}  // namespace glvl
