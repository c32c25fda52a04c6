#include "libglvl/retrieval/patch_descriptors.h"

#include <faiss/IndexFlat.h>
#include <faiss/IndexFlatCodes.h>
#include <faiss/IndexPQ.h>
#include <faiss/IndexScalarQuantizer.h>
#include <faiss/impl/AuxIndexStructures.h>
#include <faiss/impl/FaissException.h>
#include <faiss/index_factory.h>

#include <algorithm>
#include <numeric>
#include <regex>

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

// Why `description` is not an IndexOptions::descriptor_index for rows of `dims` values, or "".
// Parsed here before FAISS sees it: index_factory takes "PQ0" to a division by zero and
// "PQ8x40" to 2^40 centroids, unchecked.
std::string DescriptorIndexProblem(int dims, const std::string& description) {
  static const std::regex kProduct("PQ([0-9]{1,5})(x([0-9]{1,2}))?");
  static const std::regex kOther("SQ4|SQ6|SQ8|SQfp16|Flat");
  std::smatch product;
  if (std::regex_match(description, product, kProduct)) {
    const int m = std::stoi(product[1]);
    const int bits = product[3].matched ? std::stoi(product[3]) : 8;
    if (m < 1 || dims % m != 0) return GLVL_MESSAGE(m << " sub-quantizers do not divide them");
    if (bits < 1 || bits > 12) return GLVL_MESSAGE(bits << " bits a code");
    return "";
  }
  return std::regex_match(description, kOther) ? "" : "not one of those";
}

// The FAISS index made by its index_factory from `description` for rows of `dims` values, by
// inner product; std::invalid_argument naming the option when it is not one glvl keeps.
std::unique_ptr<faiss::IndexFlatCodes> MakeFlatCodesIndex(int dims,
                                                           const std::string& description) {
  const auto wanted = [&] {
    return GLVL_MESSAGE("IndexOptions.descriptor_index = " << description << ", must be a FAISS "
                        "index_factory string for " << dims << " values: PQ<M> or PQ<M>x<bits> "
                        "(product codes of M sub-quantizers dividing them, 1 to 12 bits, 8 "
                        "unless given), SQ4, SQ6, SQ8, SQfp16 (a code a value) or Flat (floats)");
  };
  const std::string problem = DescriptorIndexProblem(dims, description);
  GLVL_CHECK_ARG(problem.empty(), wanted() << " (" << problem << ")");
  std::unique_ptr<faiss::Index> made;
  try {
    made.reset(faiss::index_factory(dims, description.c_str(), faiss::METRIC_INNER_PRODUCT));
  } catch (const faiss::FaissException& e) {
    GLVL_THROW_ARG(wanted() << " (FAISS: " << e.msg << ")");
  }
  auto* flat = dynamic_cast<faiss::IndexFlatCodes*>(made.get());
  GLVL_CHECK(flat != nullptr);  // each of those keeps a code a patch
  made.release();
  return std::unique_ptr<faiss::IndexFlatCodes>(flat);
}

// What training taught an index of those kinds: PQ's centroids, SQ's ranges (Flat learns
// nothing: null). The index file keeps these and the codes, not FAISS's own serialization,
// whose reader allocates whatever sizes a corrupt file states.
const std::vector<float>* TrainedValues(const faiss::IndexFlatCodes& index) {
  if (const auto* pq = dynamic_cast<const faiss::IndexPQ*>(&index)) return &pq->pq.centroids;
  if (const auto* sq = dynamic_cast<const faiss::IndexScalarQuantizer*>(&index)) {
    return &sq->sq.trained;
  }
  GLVL_CHECK(dynamic_cast<const faiss::IndexFlat*>(&index) != nullptr);
  return nullptr;
}
std::vector<float>* TrainedValues(faiss::IndexFlatCodes* index) {
  return const_cast<std::vector<float>*>(TrainedValues(*index));
}

// How many values TrainedValues() holds once `fresh`, untrained, is trained: PQ sizes its
// centroids when made; SQ's ranges are counted on a copy of its quantizer trained on two rows.
std::size_t TrainedSize(const faiss::IndexFlatCodes& fresh) {
  if (const auto* sq = dynamic_cast<const faiss::IndexScalarQuantizer*>(&fresh)) {
    faiss::ScalarQuantizer probe = sq->sq;
    std::vector<float> rows(2 * fresh.d, 0.f);
    std::fill(rows.begin() + fresh.d, rows.end(), 1.f);
    probe.train(2, rows.data());
    return probe.trained.size();
  }
  const std::vector<float>* trained = TrainedValues(fresh);
  return trained ? trained->size() : 0;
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
    // The factory's "PQ128" also orders the centroids for polysemous (Hamming) search, which
    // glvl never does (its search is by inner product with the codes' centroids): a simulated
    // annealing that took longer than the rest of the training at 1,000 km2.
    pq->do_polysemous_training = false;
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
  descriptor_index_ = descriptor_index;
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
  std::size_t total = ranked_.total() * ranked_.elemSize();
  if (reduced_) {
    const std::vector<float>* trained = TrainedValues(*reduced_);
    total += reduced_->codes.size() + (trained ? trained->size() * sizeof(float) : 0);
  }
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
  out->WriteString(descriptor_index_);
  const std::vector<float>* trained = TrainedValues(*reduced_);
  out->WriteMat(trained && !trained->empty()
                    ? cv::Mat(1, static_cast<int>(trained->size()), CV_32F,
                              const_cast<float*>(trained->data()))
                    : cv::Mat());
  out->WriteMat(cv::Mat(static_cast<int>(patches_), static_cast<int>(reduced_->code_size), CV_8U,
                        const_cast<std::uint8_t*>(reduced_->codes.data())));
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
  // The index made again from its kind, then given what the file says training taught it and
  // the patches' codes, each checked against what that kind holds for this many patches.
  descriptor_index_ = in->ReadString();
  std::unique_ptr<faiss::IndexFlatCodes> index;
  try {
    index = MakeFlatCodesIndex(reduction_.output_dims(), descriptor_index_);
  } catch (const std::invalid_argument& e) {
    GLVL_THROW_IO(where_ << ": its descriptor index is corrupt (" << e.what() << ")");
  }
  const cv::Mat trained = in->ReadMat();
  const std::size_t trained_size = TrainedSize(*index);
  GLVL_CHECK_IO(trained.total() == trained_size &&
                    (trained_size == 0 || (trained.rows == 1 && trained.type() == CV_32F)),
                where_ << ": its descriptor index (" << descriptor_index_ << ") is corrupt ("
                       << trained.rows << " x " << trained.cols << " trained values of type "
                       << trained.type() << ", 1 x " << trained_size << " floats expected)");
  const cv::Mat codes = in->ReadMat();
  GLVL_CHECK_IO(codes.type() == CV_8U && codes.rows == static_cast<int>(patches_) &&
                    codes.cols == static_cast<int>(index->code_size),
                where_ << ": its descriptor index (" << descriptor_index_ << ") is corrupt ("
                       << codes.rows << " x " << codes.cols << " codes of type " << codes.type()
                       << ", " << patches_ << " x " << index->code_size << " bytes expected)");
  if (std::vector<float>* values = TrainedValues(index.get())) {
    values->assign(trained.ptr<float>(), trained.ptr<float>() + trained_size);
  }
  index->codes.assign(codes.data, codes.data + codes.total());
  index->ntotal = static_cast<faiss::Index::idx_t>(patches_);
  index->is_trained = true;
  reduced_ = std::move(index);
}

}  // namespace glvl
