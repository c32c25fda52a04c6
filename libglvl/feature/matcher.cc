#include "libglvl/feature/matcher.h"

#include <algorithm>
#include <cstdint>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <tuple>
#include <utility>

#include "libglvl/util/check.h"

namespace glvl {

bool MatcherOptions::IsValid(std::string* error) const {
  if (!(ratio > 0 && ratio <= 1)) {
    *error = GLVL_MESSAGE("MatcherOptions.ratio = " << ratio << ", must be in (0, 1]");
    return false;
  }
  if (max_matches < 0) {
    *error = GLVL_MESSAGE("MatcherOptions.max_matches = " << max_matches << ", must be >= 0");
    return false;
  }
  return true;
}

MatcherOptions MatcherOptions::FromConfig(Config& block) {
  MatcherOptions options;
  block.Read("ratio", &options.ratio);
  block.Read("mutual", &options.mutual);
  block.Read("max_matches", &options.max_matches);
  block.Accept("name");
  block.CheckNoUnknownKeys();
  ThrowIfInvalid(options, block.Where());
  return options;
}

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
    const Neighbours forward = Knn(query.descriptors, train.descriptors, query.norm, k);
    std::vector<int> nearest_query;  // of each train feature, -1 when none was found
    if (options_.mutual) {
      nearest_query.assign(train.size(), -1);
      const Neighbours backward = Knn(train.descriptors, query.descriptors, query.norm, 1);
      for (int t = 0; t < static_cast<int>(backward.size()); ++t) {
        for (const cv::DMatch& match : backward[t]) {
          if (match.trainIdx >= 0) {
            nearest_query[t] = match.trainIdx;
            break;
          }
        }
      }
    }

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
  // The `k` nearest rows of `train` for each row of `query` (1 <= k <= train.rows).
  virtual Neighbours Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm,
                         int k) const = 0;

 private:
  std::string name_;
  MatcherOptions options_;
};

class BruteForceMatcher : public KnnMatcher {
 public:
  explicit BruteForceMatcher(MatcherOptions options) : KnnMatcher("bruteforce", options) {}

 protected:
  Neighbours Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm,
                 int k) const override {
    cv::BFMatcher matcher(norm == DescriptorNorm::kHamming ? cv::NORM_HAMMING : cv::NORM_L2);
    Neighbours neighbours;
    matcher.knnMatch(query, train, neighbours, k);
    return neighbours;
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
  Neighbours Knn(const cv::Mat& query, const cv::Mat& train, DescriptorNorm norm,
                 int k) const override {
    // 4 KD-trees searched with 64 checks find the true nearest SIFT neighbour nearly always; LSH
    // with 6 tables of 12-bit keys probing neighbours 1 bit away is OpenCV's setting for ORB.
    cv::Ptr<cv::flann::IndexParams> index;
    if (norm == DescriptorNorm::kHamming) {
      index = cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1);
    } else {
      index = cv::makePtr<cv::flann::KDTreeIndexParams>(4);
    }
    cv::FlannBasedMatcher matcher(index, cv::makePtr<cv::flann::SearchParams>(64));
    Neighbours neighbours;
    ScopedTheRngSeed seed(kSeed);
    matcher.knnMatch(query, train, neighbours, k);
    return neighbours;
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
      "exact nearest neighbours (cv::BFMatcher, L2 or Hamming), ratio test and "
      "mutual check",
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
