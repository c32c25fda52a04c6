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
  const int cols = reduction_.empty() ? dims_ : reduction_.output_dims();
  ranked_ = cv::Mat::zeros(static_cast<int>(patches_), cols, CV_32F);
  for (std::size_t i = 0; i < patches_; ++i) {
    if (Has(i)) reduction_.Apply(Whole(i)).copyTo(ranked_.row(static_cast<int>(i)));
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
  return Has(i) ? ranked_.row(static_cast<int>(i)) : cv::Mat();
}

cv::Mat PatchDescriptors::Whole(std::size_t i) const {
  GLVL_CHECK(i < patches_);
  return Has(i) ? DecodeUnit(Compact(i)) : cv::Mat();
}

std::size_t PatchDescriptors::bytes() const {
  std::size_t total = ranked_.total() * ranked_.elemSize();
  for (const CompactDescriptors& row : whole_) total += row.bytes();
  return total;
}

std::vector<Candidate> PatchDescriptors::Rank(const cv::Mat& query, const std::vector<int>& patches,
                                              int k) const {
  const bool whole_query = query.cols == dims_;
  GLVL_CHECK_ARG(query.type() == CV_32F && query.rows == 1 &&
                     (whole_query || query.cols == ranked_.cols),
                 "global descriptor of " << query.cols << " values, the index has " << dims_
                                         << (reduction_.empty()
                                                 ? ""
                                                 : GLVL_MESSAGE(" (reduced to " << ranked_.cols
                                                                                << ")")));
  const bool refine = !reduction_.empty() && whole_query;
  const cv::Mat ranking_query = refine ? reduction_.Apply(query) : query;
  std::vector<Candidate> candidates;
  candidates.reserve(patches.size());
  if (patches.size() * 2 > patches_) {  // most of them: one product
    const cv::Mat scores = ranked_ * ranking_query.t();
    for (int p : patches) candidates.push_back({p, scores.at<float>(p)});
  } else {  // a prior's few: those alone, so that a frame's time does not grow with the map
    for (int p : patches) {
      candidates.push_back({p, static_cast<float>(ranked_.row(p).dot(ranking_query))});
    }
  }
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
  if (!reduction_.empty()) out->WriteMat(ranked_);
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
  for (std::size_t i = 0; i < patches_; ++i) {
    const std::string where = where_ + ": patch " + std::to_string(i) + "'s global descriptor";
    const std::uintmax_t start = in->Position();
    CompactDescriptors row = CompactDescriptors::Load(in, DescriptorNorm::kL2, where);
    GLVL_CHECK_IO(row.rows() == 0 || (row.rows() == 1 && row.cols() == dims_),
                  where << " is corrupt (" << row.rows() << " x " << row.cols() << ", "
                        << dims_ << " values expected)");
    if (!reduced) {
      whole_[i] = std::move(row);
    } else if (row.rows() > 0) {
      spans_[i] = {start, in->Position() - start};  // read again when ranked
    }
  }
  if (!reduced) {
    if (dims_ > 0) Decode();
    return;
  }
  ranked_ = in->ReadMat();
  GLVL_CHECK_IO(ranked_.rows == static_cast<int>(patches_) &&
                    ranked_.cols == reduction_.output_dims() && ranked_.type() == CV_32F &&
                    cv::checkRange(ranked_),
                where_ << ": its reduced global descriptors are corrupt (" << ranked_.rows << " x "
                       << ranked_.cols << " for " << patches_ << " patches of "
                       << reduction_.output_dims() << " values)");
}

}  // namespace glvl
