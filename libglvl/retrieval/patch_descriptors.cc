#include "libglvl/retrieval/patch_descriptors.h"

#include <faiss/IndexFlatCodes.h>
#include <faiss/IndexPQ.h>
#include <faiss/impl/AuxIndexStructures.h>
#include <faiss/impl/FaissException.h>
#include <faiss/impl/io.h>
#include <faiss/index_factory.h>
#include <faiss/index_io.h>

#include <algorithm>
#include <numeric>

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

// The FAISS index FAISS's index_factory makes from `description` for rows of `dims` values, by
// inner product; std::invalid_argument naming the option when it cannot, or when the index does
// not keep flat codes (whose distance computer scores any patch alone).
std::unique_ptr<faiss::IndexFlatCodes> MakeFlatCodesIndex(int dims,
                                                           const std::string& description) {
  const auto wanted = [&] {
    return GLVL_MESSAGE("IndexOptions.descriptor_index = " << description << ", must be a FAISS "
                        "index_factory string of a flat-codes index (PQ128, SQ8, Flat) for "
                        << dims << " values");
  };
  std::unique_ptr<faiss::Index> made;
  try {
    made.reset(faiss::index_factory(dims, description.c_str(), faiss::METRIC_INNER_PRODUCT));
  } catch (const faiss::FaissException& e) {
    GLVL_THROW_ARG(wanted() << " (FAISS: " << e.msg << ")");
  }
  auto* flat = dynamic_cast<faiss::IndexFlatCodes*>(made.get());
  GLVL_CHECK_ARG(flat != nullptr, wanted() << " (this one is not flat codes, which score a "
                                              "prior's patches alone)");
  made.release();
  return std::unique_ptr<faiss::IndexFlatCodes>(flat);
}

}  // namespace

void PatchDescriptors::CheckDescriptorIndex(int dims, const std::string& description) {
  MakeFlatCodesIndex(dims, description);
}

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

void PatchDescriptors::Finish(DescriptorReduction reduction, const std::string& descriptor_index,
                              const std::vector<std::size_t>& training) {
  reduction_ = std::move(reduction);
  if (dims_ == 0) return;
  GLVL_CHECK(reduction_.empty() || reduction_.input_dims() == dims_);
  Decode(descriptor_index, training);
}

cv::Mat PatchDescriptors::Reduce(const std::vector<std::size_t>& patches) const {
  // In batches, so that the projection is one matrix product per batch (a product per patch
  // reads the whole projection, 32 MB for VLAD's 8192 x 1024, once per patch) and only the
  // batch's whole rows are held.
  constexpr std::size_t kBatch = 1024;
  cv::Mat reduced;
  for (std::size_t first = 0; first < patches.size(); first += kBatch) {
    const std::size_t count = std::min(kBatch, patches.size() - first);
    cv::Mat batch = cv::Mat::zeros(static_cast<int>(count), dims_, CV_32F);
    for (std::size_t i = 0; i < count; ++i) {
      if (Has(patches[first + i])) Whole(patches[first + i]).copyTo(batch.row(static_cast<int>(i)));
    }
    reduced.push_back(reduction_.Apply(batch));
  }
  return reduced;
}

void PatchDescriptors::Decode(const std::string& descriptor_index,
                              const std::vector<std::size_t>& training) {
  if (reduction_.empty()) {
    ranked_ = cv::Mat::zeros(static_cast<int>(patches_), dims_, CV_32F);
    for (std::size_t i = 0; i < patches_; ++i) {
      if (Has(i)) Whole(i).copyTo(ranked_.row(static_cast<int>(i)));
    }
    return;
  }
  std::unique_ptr<faiss::IndexFlatCodes> index =
      MakeFlatCodesIndex(reduction_.output_dims(), descriptor_index);
  if (auto* pq = dynamic_cast<faiss::IndexPQ*>(index.get())) {
    // A region's sample is of 16,384 patches at most: FAISS asks 39 a centroid (9,984 for 8-bit
    // codes) and warns once per sub-quantizer below that.
    pq->pq.cp.min_points_per_centroid = 1;
  }
  std::vector<std::size_t> described;
  for (std::size_t i : training) {
    if (Has(i)) described.push_back(i);
  }
  GLVL_CHECK_ARG(!described.empty(), where_ << ": no patch to train the descriptor index on");
  const int trained_on = static_cast<int>(described.size());
  try {
    index->train(trained_on, Reduce(described).ptr<float>());
    // Every patch (a zero row for one without a descriptor, so that a row is its patch), a
    // batch at a time: only the codes are held for all of them.
    constexpr std::size_t kBatch = 16384;
    std::vector<std::size_t> batch;
    for (std::size_t first = 0; first < patches_; first += kBatch) {
      batch.resize(std::min(kBatch, patches_ - first));
      std::iota(batch.begin(), batch.end(), first);
      index->add(static_cast<faiss::Index::idx_t>(batch.size()), Reduce(batch).ptr<float>());
    }
  } catch (const faiss::FaissException& e) {
    GLVL_THROW_ARG("IndexOptions.descriptor_index = " << descriptor_index << ": FAISS could not "
                   "train it on " << trained_on << " patches (" << e.msg << ")");
  }
  faiss::VectorIOWriter writer;
  faiss::write_index(index.get(), &writer);
  reduced_bytes_ = writer.data.size();
  reduced_ = std::move(index);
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
  cv::Mat row(1, reduction_.output_dims(), CV_32F);
  reduced_->reconstruct(static_cast<faiss::Index::idx_t>(i), row.ptr<float>());
  return row;
}

cv::Mat PatchDescriptors::Whole(std::size_t i) const {
  GLVL_CHECK(i < patches_);
  return Has(i) ? DecodeUnit(Compact(i)) : cv::Mat();
}

std::size_t PatchDescriptors::bytes() const {
  std::size_t total = ranked_.total() * ranked_.elemSize() + reduced_bytes_;
  for (const CompactDescriptors& row : whole_) total += row.bytes();
  return total;
}

std::vector<Candidate> PatchDescriptors::Score(const cv::Mat& query,
                                               const std::vector<int>& patches) const {
  std::vector<Candidate> candidates(patches.size());
  if (patches.size() * 2 > patches_) {  // most of them: one product
    const cv::Mat scores = ranked_ * query.t();
    for (std::size_t c = 0; c < patches.size(); ++c) {
      candidates[c] = {patches[c], scores.at<float>(patches[c])};
    }
    return candidates;
  }
  // A prior's few patches alone, so that a frame's time does not grow with the map.
  cv::parallel_for_(cv::Range(0, static_cast<int>(patches.size())), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      candidates[c] = {patches[c], ranked_.row(patches[c]).dot(query)};
    }
  }, 16);
  return candidates;
}

std::vector<Candidate> PatchDescriptors::Search(const cv::Mat& query,
                                                const std::vector<int>& patches,
                                                std::size_t count) const {
  count = std::min(count, patches.size());
  std::vector<Candidate> candidates;
  if (count == 0) return candidates;
  if (patches.size() * 2 > patches_) {
    // Most of them: FAISS's search over every row, for as many more as there are patches left
    // out (a hole, a prior's), which are dropped.
    std::vector<char> listed(patches_, 0);
    for (int p : patches) listed[p] = 1;
    const std::size_t want = std::min(patches_, count + (patches_ - patches.size()));
    std::vector<float> scores(want);
    std::vector<faiss::Index::idx_t> labels(want);
    reduced_->search(1, query.ptr<float>(), static_cast<faiss::Index::idx_t>(want), scores.data(),
                     labels.data());
    for (std::size_t j = 0; j < want && candidates.size() < count; ++j) {
      if (labels[j] >= 0 && listed[labels[j]]) {
        candidates.push_back({static_cast<int>(labels[j]), scores[j]});
      }
    }
    std::sort(candidates.begin(), candidates.end(), Better);  // equal scores in patch order
    return candidates;
  }
  // A prior's few patches alone, so that a frame's time does not grow with the map: FAISS's
  // distance computer (the codes' inner products with the query) over those, a computer a thread.
  candidates.resize(patches.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(patches.size())), [&](const cv::Range& range) {
    const std::unique_ptr<faiss::FlatCodesDistanceComputer> scorer(
        reduced_->get_FlatCodesDistanceComputer());
    scorer->set_query(query.ptr<float>());
    for (int c = range.start; c < range.end; ++c) candidates[c] = {patches[c], (*scorer)(patches[c])};
  }, 16);
  KeepBest(&candidates, static_cast<int>(count));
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
  if (reduction_.empty()) {
    std::vector<Candidate> candidates = Score(query, patches);
    KeepBest(&candidates, k);
    return candidates;
  }
  const std::size_t all = patches.size();
  if (!whole_query) {  // a reduced row: by the reduced rows alone
    return Search(query, patches, k > 0 ? static_cast<std::size_t>(k) : all);
  }
  // The shortlist by the reduced scores, then by the whole descriptors; for k <= 0 (all), the
  // others after it by their reduced scores.
  const std::size_t shortlist = std::max(k, kShortlist);
  std::vector<Candidate> candidates =
      Search(reduction_.Apply(query), patches, k > 0 ? shortlist : all);
  const std::size_t refined = std::min(shortlist, candidates.size());
  for (std::size_t c = 0; c < refined; ++c) {
    const cv::Mat whole = Whole(candidates[c].patch);  // none: a patch the retriever did not describe
    candidates[c].score = whole.empty() ? 0.0 : whole.dot(query);
  }
  std::sort(candidates.begin(), candidates.begin() + refined, Better);
  if (k > 0) candidates.resize(std::min<std::size_t>(k, candidates.size()));
  return candidates;
}

void PatchDescriptors::Save(BinaryWriter* out) const {
  out->WriteI32(dims_);
  reduction_.Save(out);
  for (std::size_t i = 0; i < patches_; ++i) Compact(i).Save(out);  // held, or as the file has it
  if (reduction_.empty()) return;
  faiss::VectorIOWriter writer;
  faiss::write_index(reduced_.get(), &writer);
  out->WriteMat(cv::Mat(1, static_cast<int>(writer.data.size()), CV_8U, writer.data.data()));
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
    if (dims_ > 0) Decode("", {});
    return;
  }
  const cv::Mat bytes = in->ReadMat();
  GLVL_CHECK_IO(bytes.type() == CV_8U && bytes.rows == 1 && bytes.isContinuous(),
                where_ << ": its descriptor index is corrupt (" << bytes.rows << " x "
                       << bytes.cols << " of type " << bytes.type() << ", one row of bytes "
                       << "expected)");
  faiss::VectorIOReader reader;
  reader.data.assign(bytes.data, bytes.data + bytes.cols);
  std::unique_ptr<faiss::Index> index;
  try {
    index.reset(faiss::read_index(&reader));
  } catch (const faiss::FaissException& e) {
    GLVL_THROW_IO(where_ << ": its descriptor index is corrupt (FAISS: " << e.msg << ")");
  }
  auto* flat = dynamic_cast<faiss::IndexFlatCodes*>(index.get());
  GLVL_CHECK_IO(flat != nullptr && flat->d == reduction_.output_dims() &&
                    flat->ntotal == static_cast<faiss::Index::idx_t>(patches_) &&
                    flat->metric_type == faiss::METRIC_INNER_PRODUCT && flat->is_trained &&
                    flat->codes.size() == patches_ * flat->code_size,
                where_ << ": its descriptor index is corrupt (" << (flat ? "" : "not flat codes, ")
                       << index->ntotal << " rows of " << index->d << " values for " << patches_
                       << " patches of " << reduction_.output_dims() << ")");
  index.release();
  reduced_.reset(flat);
  reduced_bytes_ = static_cast<std::size_t>(bytes.cols);
}

}  // namespace glvl
