#include "libglvl/retrieval/vlad.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <random>

#include "libglvl/util/check.h"

namespace glvl {

bool VladOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(words >= 2, "VladOptions.words", words, ">= 2");
  GLVL_REQUIRE(training_samples >= words, "VladOptions.training_samples", training_samples,
               ">= words (" << words << ")");
  GLVL_REQUIRE(iterations >= 1, "VladOptions.iterations", iterations, ">= 1");
  GLVL_REQUIRE(power > 0 && power <= 1, "VladOptions.power", power, "in (0, 1]");
  return true;
}

void Bind(Config& block, VladOptions* o) {
  block.Read("words", &o->words);
  block.Read("training_samples", &o->training_samples);
  block.Read("iterations", &o->iterations);
  block.Read("power", &o->power);
}

VladOptions VladOptions::FromConfig(Config& block) { return ReadOptions<VladOptions>(block); }

Config VladOptions::ToConfig() const { return WriteOptions(*this); }

namespace {

// Local descriptors as CV_32F rows: binary ones unpacked to one 0/1 float per bit.
cv::Mat AsFloat(const Features& features) {
  if (features.norm == DescriptorNorm::kL2) return features.descriptors;
  const cv::Mat& bytes = features.descriptors;
  cv::Mat bits(bytes.rows, bytes.cols * 8, CV_32F);
  for (int r = 0; r < bytes.rows; ++r) {
    const uchar* in = bytes.ptr<uchar>(r);
    float* out = bits.ptr<float>(r);
    for (int c = 0; c < bytes.cols * 8; ++c) out[c] = (in[c / 8] >> (7 - c % 8)) & 1 ? 1.f : 0.f;
  }
  return bits;
}

class Vlad : public GlobalDescriptor {
 public:
  explicit Vlad(const VladOptions& options) : options_(options) {}

  std::string Name() const override { return "vlad"; }
  bool NeedsTraining() const override { return true; }
  bool DescribesPixels() const override { return false; }
  bool ConcurrentDescribe() const override { return true; }

  void Train(const std::vector<Features>& patch_features, int seed) override {
    // Sample descriptors uniformly over all patches, reproducibly.
    std::vector<std::pair<int, int>> all;
    for (std::size_t p = 0; p < patch_features.size(); ++p) {
      for (std::size_t i = 0; i < patch_features[p].size(); ++i) all.emplace_back(p, i);
    }
    GLVL_CHECK_ARG(static_cast<int>(all.size()) >= options_.words,
                   "vlad: the map gives only " << all.size() << " local features, fewer than "
                                               << options_.words << " words; use fewer words or "
                                               << "a detector that finds more");
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(std::min<std::size_t>(all.size(), options_.training_samples));
    std::sort(all.begin(), all.end());
    std::vector<cv::Mat> converted(patch_features.size());
    cv::Mat samples;
    for (const auto& [p, i] : all) {
      if (converted[p].empty()) converted[p] = AsFloat(patch_features[p]);
      samples.push_back(converted[p].row(i));
    }
    cv::Mat labels;
    cv::theRNG().state =
        static_cast<std::uint64_t>(seed) * 2654435761u + 1;  // cv::kmeans seeds from it
    cv::kmeans(samples, options_.words, labels,
               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                options_.iterations, 1e-4),
               1, cv::KMEANS_PP_CENTERS, centres_);
    Prepare();
  }

  cv::Mat Describe(const cv::Mat&, const Features& features) const override {
    GLVL_CHECK_ARG(!centres_.empty(), "vlad: describe called before the vocabulary was learned");
    const int dims = centres_.cols;
    cv::Mat vlad = cv::Mat::zeros(options_.words, dims, CV_32F);
    if (!features.empty()) {
      const cv::Mat descriptors = AsFloat(features);
      GLVL_CHECK_ARG(descriptors.cols == dims, "vlad: descriptors have "
                                                   << descriptors.cols << " values, the vocabulary "
                                                   << dims);
      // Nearest centre of every descriptor: |d - c|^2 = |d|^2 - 2 d.c + |c|^2.
      cv::Mat dots = descriptors * centres_.t();
      for (int r = 0; r < descriptors.rows; ++r) {
        const float* dot = dots.ptr<float>(r);
        int best = 0;
        float best_score = -std::numeric_limits<float>::infinity();
        for (int k = 0; k < options_.words; ++k) {
          const float score = 2 * dot[k] - centre_norms_[k];
          if (score > best_score) best_score = score, best = k;
        }
        // The residual added in place (a row expression per feature would allocate twice).
        const float* d = descriptors.ptr<float>(r);
        const float* c = centres_.ptr<float>(best);
        float* v = vlad.ptr<float>(best);
        for (int j = 0; j < dims; ++j) v[j] += d[j] - c[j];
      }
    }
    for (int k = 0; k < options_.words; ++k) {  // intra-normalisation
      const double norm = cv::norm(vlad.row(k));
      if (norm > 0) vlad.row(k) /= norm;
    }
    vlad = vlad.reshape(1, 1);
    for (int i = 0; i < vlad.cols; ++i) {
      float& v = vlad.at<float>(i);
      v = std::copysign(std::pow(std::abs(v), static_cast<float>(options_.power)), v);
    }
    const double norm = cv::norm(vlad);
    if (norm > 0) vlad /= norm;
    return vlad;
  }

  void Save(BinaryWriter* out) const override { out->WriteMat(centres_); }
  void Load(BinaryReader* in) override {
    centres_ = in->ReadMat();
    GLVL_CHECK_IO(centres_.rows == options_.words && centres_.type() == CV_32F &&
                      centres_.cols > 0 && cv::checkRange(centres_),
                  "vlad: the index's vocabulary has " << centres_.rows << " words of "
                                                      << centres_.cols
                                                      << " values, expected " << options_.words
                                                      << " words of finite floats");
    Prepare();
  }

 private:
  void Prepare() {
    centre_norms_.resize(centres_.rows);
    for (int k = 0; k < centres_.rows; ++k) centre_norms_[k] = centres_.row(k).dot(centres_.row(k));
  }

  VladOptions options_;
  cv::Mat centres_;                  // words x dims, CV_32F
  std::vector<float> centre_norms_;  // |c|^2
};

}  // namespace

std::unique_ptr<GlobalDescriptor> CreateVlad(const VladOptions& options) {
  return std::make_unique<Vlad>(options);
}

}  // namespace glvl
