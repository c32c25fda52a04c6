#include "libglvl/feature/matcher.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <tuple>
#include <utility>

#include "libglvl/util/check.h"

namespace glvl {

bool MatcherOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(ratio > 0 && ratio <= 1, "MatcherOptions.ratio", ratio, "in (0, 1]");
  GLVL_REQUIRE(max_matches >= 0, "MatcherOptions.max_matches", max_matches, ">= 0");
  return true;
}

void Bind(Config& block, MatcherOptions* o) {
  block.Read("ratio", &o->ratio);
  block.Read("mutual", &o->mutual);
  block.Read("max_matches", &o->max_matches);
  block.Accept("name");  // the plugin's name, read by the registry
}

MatcherOptions MatcherOptions::FromConfig(Config& block) {
  return ReadOptions<MatcherOptions>(block);
}

Config MatcherOptions::ToConfig() const { return WriteOptions(*this); }

namespace {

// For each query row, its nearest train rows, nearest first.
using Neighbours = std::vector<std::vector<cv::DMatch>>;

void CheckFeatures(const Features& features, const char* side) {
  const int type = DescriptorType(features.norm);
  GLVL_CHECK_ARG(features.descriptors.rows == static_cast<int>(features.size()) &&
                     features.descriptors.type() == type && features.descriptors.cols > 0,
                 "Match: the " << side << " features have " << features.size()
                               << " keypoints and descriptors of "
                               << cv::typeToString(features.descriptors.type()) << " "
                               << features.descriptors.cols << "x" << features.descriptors.rows
                               << "; expected one " << cv::typeToString(type) << " row per keypoint"
                               << " for the " << DescriptorNormName(features.norm) << " norm");
}

// The nearest-neighbour search differs between matchers; the tests on its result are shared.
class KnnMatcher : public Matcher {
 public:
  KnnMatcher(std::string name, MatcherOptions options)
      : name_(std::move(name)), options_(options) {}

  std::vector<cv::DMatch> Match(const Features& query, const Features& train) const final {
    if (query.empty() || train.empty()) return {};
    CheckFeatures(query, "query");
    CheckFeatures(train, "train");
    GLVL_CHECK_ARG(query.norm == train.norm,
                   "Match: the query features use the "
                       << DescriptorNormName(query.norm) << " norm but the train features use "
                       << DescriptorNormName(train.norm) << "; match features of one detector");
    GLVL_CHECK_ARG(query.descriptors.cols == train.descriptors.cols,
                   "Match: the query descriptors have "
                       << query.descriptors.cols << " columns but the train descriptors have "
                       << train.descriptors.cols);

    const int k = std::min(2, train.descriptors.rows);
    Neighbours forward;
    std::vector<int> nearest_query;  // of each train feature, -1 when none was found
    Knn(query.descriptors, train.descriptors, query.norm, k, &forward,
        options_.mutual ? &nearest_query : nullptr);

    std::vector<cv::DMatch> matches;
    for (int q = 0; q < static_cast<int>(forward.size()); ++q) {
      // LSH may find fewer than two neighbours (or none); drop any invalid entry.
      std::vector<cv::DMatch> candidates;
      for (const cv::DMatch& match : forward[q]) {
        if (match.trainIdx >= 0 && match.trainIdx < static_cast<int>(train.size())) {
          candidates.push_back(match);
        }
      }
      if (candidates.empty()) continue;
      cv::DMatch best = candidates[0];
      best.queryIdx = q;
      if (options_.ratio < 1 && candidates.size() >= 2 &&
          !(best.distance < options_.ratio * candidates[1].distance)) {
        continue;
      }
      if (options_.mutual && nearest_query[best.trainIdx] != q) continue;
      matches.push_back(best);
    }

    std::sort(matches.begin(), matches.end(), [](const cv::DMatch& a, const cv::DMatch& b) {
      return std::tie(a.distance, a.queryIdx, a.trainIdx) <
             std::tie(b.distance, b.queryIdx, b.trainIdx);
    });
    if (options_.max_matches > 0 &&
        matches.size() > static_cast<std::size_t>(options_.max_matches)) {
      matches.resize(options_.max_matches);
    }
    return matches;
  }

  std::string Name() const override { return name_; }

 protected:
  // The `k` nearest rows of `train` for each row of `query` (1 <= k <= train.rows) into
  // `forward`; when `nearest_query` is not null, the nearest row of `query` for each row of
  // `train` into it (-1 where none was found).
  virtual void Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm, int k,
                   Neighbours* forward, std::vector<int>* nearest_query) const = 0;

  // Knn() with a cv::DescriptorMatcher, which searches each direction separately.
  static void KnnWith(cv::DescriptorMatcher& matcher, const cv::Mat& query, const cv::Mat& train,
                      int k, Neighbours* forward, std::vector<int>* nearest_query) {
    matcher.knnMatch(query, train, *forward, k);
    if (nearest_query == nullptr) return;
    Neighbours backward;
    matcher.knnMatch(train, query, backward, 1);
    nearest_query->assign(train.rows, -1);
    for (int t = 0; t < static_cast<int>(backward.size()); ++t) {
      for (const cv::DMatch& match : backward[t]) {
        if (match.trainIdx >= 0) {
          (*nearest_query)[t] = match.trainIdx;
          break;
        }
      }
    }
  }

 private:
  std::string name_;
  MatcherOptions options_;
};

// Exact L2 nearest neighbours of float descriptors from their dot products:
// |q - t|^2 = |q|^2 + |t|^2 - 2 q.t, with every q.t of a block of query rows from one matrix
// product (Eigen's cache-blocked, vectorised GEMM), runs of blocks in parallel
// (cv::parallel_for_).
// cv::BFMatcher computes each distance on its own and the mutual check runs it a second time the
// other way; here one product serves both directions. Measured on 2 cores (2000 x 1500 64-D,
// 1000 x 1000 and 2500 x 2500 128-D unit descriptors): 1.5-1.7x faster than cv::BFMatcher one
// way, 2.6-3.1x with the mutual check. Ties go to the lower index, as cv::BFMatcher's;
// candidates closer than the expansion's rounding (about 1e-7 of the squared norms) may rank
// either way.
// The two nearest train rows of query row i (index, -1 for none), from its dot products with
// every train row: squared distances by the expansion ||q||^2 + ||t||^2 - 2 q.t. With
// best_of_column, also keeps i for each train row it is nearer to than the queries before it.
void NearestTwo(const float* dot, float q_norm, const Eigen::RowVectorXf& t_norms, int i,
                int index[2], float* best_of_column, int* index_of_column) {
  const float infinity = std::numeric_limits<float>::infinity();
  float best[2] = {infinity, infinity};
  for (int j = 0; j < t_norms.size(); ++j) {
    const float d2 = std::max(q_norm + t_norms[j] - 2 * dot[j], 0.f);
    if (d2 < best[1]) {
      if (d2 < best[0]) {
        best[1] = best[0], index[1] = index[0];
        best[0] = d2, index[0] = j;
      } else {
        best[1] = d2, index[1] = j;
      }
    }
    if (best_of_column != nullptr && d2 < best_of_column[j]) {
      best_of_column[j] = d2;
      index_of_column[j] = i;
    }
  }
}

// The nearest query of each train row over the stripes' own (ties: the earlier stripe, which
// holds the lower query index).
void MergeStripes(const std::vector<std::vector<float>>& column_best,
                  const std::vector<std::vector<int>>& column_index,
                  std::vector<int>* nearest_query) {
  const std::size_t train_rows = column_best.empty() ? 0 : column_best[0].size();
  nearest_query->assign(train_rows, -1);
  for (std::size_t j = 0; j < train_rows; ++j) {
    float best = std::numeric_limits<float>::infinity();
    for (std::size_t stripe = 0; stripe < column_best.size(); ++stripe) {
      if (column_best[stripe][j] < best) {
        best = column_best[stripe][j];
        (*nearest_query)[j] = column_index[stripe][j];
      }
    }
  }
}

void KnnL2ByProduct(const cv::Mat& query_rows, const cv::Mat& train_rows, int k,
                    Neighbours* forward, std::vector<int>* nearest_query) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  GLVL_CHECK(query_rows.type() == CV_32F && train_rows.type() == CV_32F && k >= 1 && k <= 2);
  const cv::Mat query = query_rows.isContinuous() ? query_rows : query_rows.clone();
  const cv::Mat train = train_rows.isContinuous() ? train_rows : train_rows.clone();
  const Eigen::Map<const RowMajor> q(query.ptr<float>(), query.rows, query.cols);
  const Eigen::Map<const RowMajor> t(train.ptr<float>(), train.rows, train.cols);
  const Eigen::VectorXf q_norms = q.rowwise().squaredNorm();
  const Eigen::RowVectorXf t_norms = t.rowwise().squaredNorm().transpose();
  // Query rows per product: up to 256, fewer against a large train set, so that the block of
  // dot products (rows x train.rows floats) stays within 4 MB per thread.
  const int block_rows = std::clamp((1 << 20) / std::max(1, train.rows), 8, 256);
  const int blocks = (query.rows + block_rows - 1) / block_rows;
  // Contiguous runs of blocks, four per thread (a busy core then holds up a quarter of its share).
  // Each keeps the nearest query of every train row; the runs are merged in order, so ties go to
  // the lower query index however many threads ran.
  const int stripes = std::clamp(4 * cv::getNumThreads(), 1, blocks);
  const float infinity = std::numeric_limits<float>::infinity();
  std::vector<std::vector<float>> column_best(nearest_query ? stripes : 0);
  std::vector<std::vector<int>> column_index(nearest_query ? stripes : 0);
  forward->assign(query.rows, {});
  cv::parallel_for_(cv::Range(0, stripes), [&](const cv::Range& range) {
    RowMajor dots(block_rows, train.rows);
    for (int stripe = range.start; stripe < range.end; ++stripe) {
      float* best_of_column = nullptr;
      int* index_of_column = nullptr;
      if (nearest_query != nullptr) {
        column_best[stripe].assign(train.rows, infinity);
        column_index[stripe].assign(train.rows, -1);
        best_of_column = column_best[stripe].data();
        index_of_column = column_index[stripe].data();
      }
      const int end_block = (stripe + 1) * blocks / stripes;
      for (int block = stripe * blocks / stripes; block < end_block; ++block) {
        const int first = block * block_rows, rows = std::min(block_rows, query.rows - first);
        dots.topRows(rows).noalias() = q.middleRows(first, rows) * t.transpose();
        for (int r = 0; r < rows; ++r) {
          const int i = first + r;
          const float* dot = dots.row(r).data();
          int index[2] = {-1, -1};
          NearestTwo(dot, q_norms[i], t_norms, i, index, best_of_column, index_of_column);
          std::vector<cv::DMatch>& neighbours = (*forward)[i];
          for (int n = 0; n < k && index[n] >= 0; ++n) {
            // The expansion loses digits when the distance is small against the norms: the two
            // distances reported (for the ratio test and the ranking) are computed directly.
            neighbours.emplace_back(i, index[n], (q.row(i) - t.row(index[n])).norm());
          }
          if (neighbours.size() == 2 && neighbours[1].distance < neighbours[0].distance) {
            std::swap(neighbours[0], neighbours[1]);
          }
        }
      }
    }
  });
  if (nearest_query != nullptr) MergeStripes(column_best, column_index, nearest_query);
}

class BruteForceMatcher : public KnnMatcher {
 public:
  explicit BruteForceMatcher(MatcherOptions options) : KnnMatcher("bruteforce", options) {}

 protected:
  void Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm, int k,
           Neighbours* forward, std::vector<int>* nearest_query) const override {
    if (norm == DescriptorNorm::kL2) {
      KnnL2ByProduct(query, train, k, forward, nearest_query);
      return;
    }
    cv::BFMatcher matcher(cv::NORM_HAMMING);
    KnnWith(matcher, query, train, k, forward, nearest_query);
  }
};

// FLANN draws its random KD-tree splits and LSH bit masks from cv::theRNG() (a per-thread
// generator). This seeds it for one index build and then restores the caller's state.
class ScopedTheRngSeed {
 public:
  explicit ScopedTheRngSeed(std::uint64_t seed) : saved_(cv::theRNG().state) {
    cv::theRNG().state = seed;
  }
  ~ScopedTheRngSeed() { cv::theRNG().state = saved_; }
  ScopedTheRngSeed(const ScopedTheRngSeed&) = delete;
  ScopedTheRngSeed& operator=(const ScopedTheRngSeed&) = delete;

 private:
  std::uint64_t saved_;
};

class FlannMatcher : public KnnMatcher {
 public:
  explicit FlannMatcher(MatcherOptions options) : KnnMatcher("flann", options) {}

 protected:
  void Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm, int k,
           Neighbours* forward, std::vector<int>* nearest_query) const override {
    // 4 KD-trees searched with 64 checks find the true nearest SIFT neighbour nearly always; LSH
    // with 6 tables of 12-bit keys probing neighbours 1 bit away is OpenCV's setting for ORB.
    cv::Ptr<cv::flann::IndexParams> index;
    if (norm == DescriptorNorm::kHamming) {
      index = cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1);
    } else {
      index = cv::makePtr<cv::flann::KDTreeIndexParams>(4);
    }
    cv::FlannBasedMatcher matcher(index, cv::makePtr<cv::flann::SearchParams>(64));
    ScopedTheRngSeed seed(kSeed);
    KnnWith(matcher, query, train, k, forward, nearest_query);
  }

 private:
  static constexpr std::uint64_t kSeed = 0x676c766c;  // "glvl"
};

}  // namespace

Registry<Matcher>& MatcherRegistry() {
  static Registry<Matcher> registry("matcher");
  return registry;
}

void RegisterBuiltinMatchers(Registry<Matcher>* registry) {
  registry->Register(
      "bruteforce",
      "exact nearest neighbours (L2: from matrix products of the descriptors; Hamming: "
      "cv::BFMatcher), ratio test and mutual check",
      [](Config& block) -> std::unique_ptr<Matcher> {
        return std::make_unique<BruteForceMatcher>(MatcherOptions::FromConfig(block));
      });
  registry->Register("flann",
                     "approximate nearest neighbours (FLANN KD-trees for L2, LSH for Hamming, "
                     "seeded), ratio test and mutual check",
                     [](Config& block) -> std::unique_ptr<Matcher> {
                       return std::make_unique<FlannMatcher>(MatcherOptions::FromConfig(block));
                     });
}

}  // namespace glvl
