#include "libglvl/feature/matcher.h"

#include <map>
#include <opencv2/features2d.hpp>
#include <set>
#include <stdexcept>
#include <utility>

#include "tests/test_util.h"

namespace glvl {
namespace {

std::unique_ptr<Matcher> CreateMatcher(const std::string& name, const std::string& options = "") {
  RegisterBuiltinMatchers(&MatcherRegistry());
  Config block = Config::Parse("name: " + name + "\n" + options, "test.yaml");
  return MatcherRegistry().Create(block);
}

// L2 features with the given descriptor rows; keypoints are placeholders.
Features FloatFeatures(const std::vector<std::vector<float>>& rows) {
  Features features;
  features.norm = DescriptorNorm::kL2;
  features.descriptors =
      cv::Mat(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_32F);
  for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
    for (int j = 0; j < features.descriptors.cols; ++j) {
      features.descriptors.at<float>(i, j) = rows[i][j];
    }
    features.keypoints.emplace_back(cv::Point2f(i, 0), 1.f);
  }
  return features;
}

// `count` random descriptors of `width` columns (CV_32F in [0, 1) or random CV_8U bytes).
Features RandomFeatures(DescriptorNorm norm, int count, int width, std::uint64_t seed) {
  cv::RNG rng(seed);
  Features features;
  features.norm = norm;
  features.descriptors.create(count, width, DescriptorType(norm));
  if (norm == DescriptorNorm::kL2) {
    rng.fill(features.descriptors, cv::RNG::UNIFORM, 0.0, 1.0);
  } else {
    rng.fill(features.descriptors, cv::RNG::UNIFORM, 0, 256);
  }
  for (int i = 0; i < count; ++i) features.keypoints.emplace_back(cv::Point2f(i, 0), 1.f);
  return features;
}

// The rows of `train` in the order `order`, slightly perturbed: a small offset for L2, a few
// flipped bits for Hamming.
Features PerturbedCopy(const Features& train, const std::vector<int>& order, std::uint64_t seed) {
  cv::RNG rng(seed);
  Features query;
  query.norm = train.norm;
  query.descriptors.create(static_cast<int>(order.size()), train.descriptors.cols,
                           train.descriptors.type());
  for (int i = 0; i < static_cast<int>(order.size()); ++i) {
    train.descriptors.row(order[i]).copyTo(query.descriptors.row(i));
    if (train.norm == DescriptorNorm::kL2) {
      for (int j = 0; j < query.descriptors.cols; ++j) {
        query.descriptors.at<float>(i, j) += static_cast<float>(rng.uniform(-0.01, 0.01));
      }
    } else {
      for (int flip = 0; flip < 3; ++flip) {
        const int bit = rng.uniform(0, query.descriptors.cols * 8);
        query.descriptors.at<uchar>(i, bit / 8) ^= static_cast<uchar>(1 << (bit % 8));
      }
    }
    query.keypoints.push_back(train.keypoints[order[i]]);
  }
  return query;
}

std::set<std::pair<int, int>> Pairs(const std::vector<cv::DMatch>& matches) {
  std::set<std::pair<int, int>> pairs;
  for (const cv::DMatch& match : matches) pairs.insert({match.queryIdx, match.trainIdx});
  return pairs;
}

TEST_CASE("Matcher: finds the nearest neighbours of perturbed copies", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const auto [norm, width] = GENERATE(
      table<DescriptorNorm, int>({{DescriptorNorm::kL2, 128}, {DescriptorNorm::kHamming, 32}}));
  CAPTURE(name, DescriptorNormName(norm));
  const Features train = RandomFeatures(norm, 300, width, 1);
  std::vector<int> order;
  for (int i = 0; i < 300; i += 2) order.push_back((i * 7) % 300);  // 150 distinct rows
  const Features query = PerturbedCopy(train, order, 2);

  const std::vector<cv::DMatch> matches = CreateMatcher(name)->Match(query, train);
  int correct = 0;
  for (const cv::DMatch& match : matches) correct += match.trainIdx == order[match.queryIdx];
  CHECK(correct == static_cast<int>(matches.size()));
  CHECK(matches.size() >= 145);  // LSH may miss a few; exact search finds all 150
  if (name == "bruteforce") CHECK(matches.size() == 150);
  for (std::size_t i = 1; i < matches.size(); ++i) {
    CHECK(matches[i - 1].distance <= matches[i].distance);
  }
}

TEST_CASE("Matcher: bruteforce L2 gives cv::BFMatcher's matches", "[feature]") {
  // The L2 search works from matrix products (blocks of up to 256 query rows, fewer against a
  // large train set, run in parallel); the answer must be cv::BFMatcher's on sizes across block
  // edges, with and without the mutual check and ratio.
  const auto [queries, trains, width] = GENERATE(table<int, int, int>(
      {{700, 600, 64}, {256, 1, 128}, {1, 300, 128}, {513, 2, 8}, {300, 150000, 8}}));
  const std::string options = GENERATE("ratio: 1\nmutual: false\n", "ratio: 0.9\nmutual: true\n",
                                       "ratio: 0.8\nmutual: false\n");
  CAPTURE(queries, trains, width, options);
  // Half the queries are near copies of train rows (clear matches), the rest random (ambiguous).
  const Features train = RandomFeatures(DescriptorNorm::kL2, trains, width, 8);
  Features query = RandomFeatures(DescriptorNorm::kL2, queries, width, 7);
  std::vector<int> copied;
  for (int i = 0; i < (queries + 1) / 2; ++i) copied.push_back(i % trains);
  PerturbedCopy(train, copied, 9).descriptors.copyTo(query.descriptors.rowRange(0, copied.size()));
  const std::vector<cv::DMatch> got = CreateMatcher("bruteforce", options)->Match(query, train);

  // The expected matches, from cv::BFMatcher and the same ratio and mutual rules.
  Config block = Config::Parse(options, "test.yaml");
  const MatcherOptions rules = MatcherOptions::FromConfig(block);
  cv::BFMatcher bf(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> forward, backward;
  bf.knnMatch(query.descriptors, train.descriptors, forward, std::min(2, trains));
  bf.knnMatch(train.descriptors, query.descriptors, backward, 1);
  std::map<std::pair<int, int>, float> expected;
  for (const std::vector<cv::DMatch>& neighbours : forward) {
    const cv::DMatch& best = neighbours[0];
    if (rules.ratio < 1 && neighbours.size() == 2 &&
        !(best.distance < rules.ratio * neighbours[1].distance)) {
      continue;
    }
    if (rules.mutual && backward[best.trainIdx][0].trainIdx != best.queryIdx) continue;
    expected[{best.queryIdx, best.trainIdx}] = best.distance;
  }
  REQUIRE(!expected.empty());
  REQUIRE(got.size() == expected.size());
  for (const cv::DMatch& match : got) {
    const auto it = expected.find({match.queryIdx, match.trainIdx});
    REQUIRE(it != expected.end());
    CHECK(match.distance == Approx(it->second).margin(1e-4));
  }
}

TEST_CASE("Matcher: distances are L2 (not squared) or bit counts", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const Features train = FloatFeatures({{0, 0}, {10, 10}});
  const Features query = FloatFeatures({{3, 4}});
  const std::vector<cv::DMatch> matches = CreateMatcher(name, "ratio: 1\n")->Match(query, train);
  REQUIRE(matches.size() == 1);
  CHECK(matches[0].queryIdx == 0);
  CHECK(matches[0].trainIdx == 0);
  CHECK(matches[0].distance == Approx(5.0));

  Features binary_train = RandomFeatures(DescriptorNorm::kHamming, 1, 32, 3);
  Features binary_query = binary_train;
  binary_query.descriptors = binary_train.descriptors.clone();
  binary_query.descriptors.at<uchar>(0, 0) ^= 0x0f;  // 4 bits differ
  const std::vector<cv::DMatch> binary =
      CreateMatcher("bruteforce")->Match(binary_query, binary_train);
  REQUIRE(binary.size() == 1);
  CHECK(binary[0].distance == 4.0f);
}

TEST_CASE("Matcher: the ratio test drops an ambiguous match", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  // Query 0 is about as near to train 0 as to train 1; query 1 is clearly nearest to train 2.
  const Features train = FloatFeatures({{0, 0}, {0, 1.1f}, {10, 0}});
  const Features query = FloatFeatures({{0, 0.5f}, {10, 0.1f}});
  const auto with_test = CreateMatcher(name, "ratio: 0.8\nmutual: false\n")->Match(query, train);
  const auto without = CreateMatcher(name, "ratio: 1\nmutual: false\n")->Match(query, train);
  CHECK(Pairs(with_test) == std::set<std::pair<int, int>>{{1, 2}});
  CHECK(Pairs(without) == std::set<std::pair<int, int>>{{0, 0}, {1, 2}});
}

TEST_CASE("Matcher: the mutual check drops a one-sided match", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  // Both queries are nearest to train 0, whose nearest query is query 0.
  const Features train = FloatFeatures({{0, 0}, {20, 20}});
  const Features query = FloatFeatures({{0, 1}, {0, 3}});
  const auto mutual = CreateMatcher(name, "ratio: 1\nmutual: true\n")->Match(query, train);
  const auto one_sided = CreateMatcher(name, "ratio: 1\nmutual: false\n")->Match(query, train);
  CHECK(Pairs(mutual) == std::set<std::pair<int, int>>{{0, 0}});
  CHECK(Pairs(one_sided) == std::set<std::pair<int, int>>{{0, 0}, {1, 0}});
}

TEST_CASE("Matcher: max_matches keeps the best matches", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const Features train = RandomFeatures(DescriptorNorm::kL2, 100, 16, 4);
  std::vector<int> order;
  for (int i = 0; i < 100; ++i) order.push_back(i);
  const Features query = PerturbedCopy(train, order, 5);
  const auto all = CreateMatcher(name)->Match(query, train);
  const auto best = CreateMatcher(name, "max_matches: 10\n")->Match(query, train);
  REQUIRE(all.size() > 10);
  REQUIRE(best.size() == 10);
  for (int i = 0; i < 10; ++i) {
    CHECK(best[i].queryIdx == all[i].queryIdx);
    CHECK(best[i].trainIdx == all[i].trainIdx);
  }
}

TEST_CASE("Matcher: a single train feature is matched without a ratio test", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const Features train = FloatFeatures({{1, 1}});
  const Features query = FloatFeatures({{1, 2}, {5, 5}});
  const auto matches = CreateMatcher(name, "mutual: true\n")->Match(query, train);
  CHECK(Pairs(matches) == std::set<std::pair<int, int>>{{0, 0}});
}

TEST_CASE("Matcher: empty features on either side give no matches", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const std::unique_ptr<Matcher> matcher = CreateMatcher(name);
  const Features some = RandomFeatures(DescriptorNorm::kHamming, 5, 32, 6);
  CHECK(matcher->Match(Features{}, some).empty());
  CHECK(matcher->Match(some, Features{}).empty());
  CHECK(matcher->Match(Features{}, Features{}).empty());
}

TEST_CASE("Matcher: mismatched norms, widths or malformed features throw", "[feature]") {
  const std::string name = GENERATE("bruteforce", "flann");
  const std::unique_ptr<Matcher> matcher = CreateMatcher(name);
  const Features l2 = RandomFeatures(DescriptorNorm::kL2, 5, 128, 7);
  const Features hamming = RandomFeatures(DescriptorNorm::kHamming, 5, 32, 8);
  GLVL_CHECK_THROWS(matcher->Match(l2, hamming), std::invalid_argument,
                    "the query features use the L2 norm but the train features use Hamming");
  const Features narrow = RandomFeatures(DescriptorNorm::kL2, 5, 64, 9);
  GLVL_CHECK_THROWS(matcher->Match(l2, narrow), std::invalid_argument,
                    "the query descriptors have 128 columns but the train descriptors have 64");
  Features short_rows = l2;
  short_rows.descriptors = l2.descriptors.rowRange(0, 3);
  GLVL_CHECK_THROWS(matcher->Match(short_rows, l2), std::invalid_argument,
                    "the query features have 5 keypoints and descriptors of CV_32FC1 128x3");
  Features wrong_type = hamming;
  wrong_type.norm = DescriptorNorm::kL2;
  GLVL_CHECK_THROWS(matcher->Match(l2, wrong_type), std::invalid_argument,
                    "expected one CV_32FC1 row per keypoint for the L2 norm");
}

TEST_CASE("Matcher: FLANN is deterministic and leaves cv::theRNG() as it was", "[feature]") {
  const DescriptorNorm norm = GENERATE(DescriptorNorm::kL2, DescriptorNorm::kHamming);
  const int width = norm == DescriptorNorm::kL2 ? 64 : 32;
  const Features train = RandomFeatures(norm, 2000, width, 10);
  const Features query = RandomFeatures(norm, 500, width, 11);  // unrelated: approximate results
  const std::unique_ptr<Matcher> matcher = CreateMatcher("flann", "ratio: 1\nmutual: false\n");
  cv::theRNG().state = 12345;
  const auto first = matcher->Match(query, train);
  CHECK(cv::theRNG().state == 12345);
  cv::theRNG().state = 987654321;
  const auto second = matcher->Match(query, train);
  REQUIRE(first.size() == second.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    CHECK(first[i].queryIdx == second[i].queryIdx);
    CHECK(first[i].trainIdx == second[i].trainIdx);
    CHECK(first[i].distance == second[i].distance);
  }
}

TEST_CASE("MatcherOptions: FromConfig reads every field and writes back defaults", "[feature]") {
  Config block = Config::Parse("name: flann\nratio: 0.7\nmax_matches: 500\n", "run.yaml");
  const MatcherOptions options = MatcherOptions::FromConfig(block);
  CHECK(options.ratio == 0.7);
  CHECK(options.mutual == true);
  CHECK(options.max_matches == 500);
  CHECK(block.Require<bool>("mutual") == true);  // the resolved config holds the default

  Config off = Config::Parse("mutual: false\nratio: 1\n");
  CHECK(MatcherOptions::FromConfig(off).mutual == false);
}

TEST_CASE("MatcherOptions: an unknown key is rejected with the known keys", "[feature]") {
  Config block =
      Config::Parse("matcher:\n  name: flann\n  raito: 0.7\n", "run.yaml").Block("matcher");
  GLVL_CHECK_THROWS(
      MatcherOptions::FromConfig(block), std::invalid_argument,
      "run.yaml: matcher: unknown key 'raito'; known keys: max_matches, mutual, name, "
      "ratio");
}

TEST_CASE("MatcherOptions: invalid values are rejected with the IsValid message", "[feature]") {
  const auto [yaml, message] = GENERATE(table<std::string, std::string>({
      {"ratio: 0", "MatcherOptions.ratio = 0, must be in (0, 1]"},
      {"ratio: 1.5", "MatcherOptions.ratio = 1.5, must be in (0, 1]"},
      {"ratio: -0.2", "MatcherOptions.ratio = -0.2, must be in (0, 1]"},
      {"max_matches: -1", "MatcherOptions.max_matches = -1, must be >= 0"},
  }));
  Config block = Config::Parse(yaml);
  GLVL_CHECK_THROWS(MatcherOptions::FromConfig(block), std::invalid_argument, message);
  std::string error;
  MatcherOptions defaults;
  CHECK(defaults.IsValid(&error));
}

TEST_CASE("MatcherRegistry: the built-in matchers by name", "[feature]") {
  CHECK(&MatcherRegistry() == &MatcherRegistry());
  RegisterBuiltinMatchers(&MatcherRegistry());
  RegisterBuiltinMatchers(&MatcherRegistry());  // idempotent
  CHECK(MatcherRegistry().Names() == std::vector<std::string>{"bruteforce", "flann"});
  CHECK(CreateMatcher("bruteforce")->Name() == "bruteforce");
  CHECK(CreateMatcher("flann")->Name() == "flann");
  Config typo = Config::Parse("name: flann\nmutal: true\n", "run.yaml");
  GLVL_CHECK_THROWS(MatcherRegistry().Create(typo), std::invalid_argument, "unknown key 'mutal'");
  Config unknown = Config::Parse("name: kdtree\n", "run.yaml");
  GLVL_CHECK_THROWS(MatcherRegistry().Create(unknown), std::invalid_argument,
                    "unknown matcher 'kdtree'; registered: bruteforce, flann");
}

}  // namespace
}  // namespace glvl
