#include "libglvl/localization/integrity.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "libglvl/util/check.h"

namespace glvl {

bool IntegrityOptions::IsValid(std::string* error) const {
  GLVL_REQUIRE(min_confidence >= 0 && min_confidence < 1, "IntegrityOptions.min_confidence",
               min_confidence, "in [0, 1) (0: report every fix)");
  GLVL_REQUIRE(risk > 0 && risk < 0.5, "IntegrityOptions.risk", risk, "in (0, 0.5)");
  GLVL_REQUIRE(std::isfinite(model.intercept) &&
                   std::all_of(model.weights.begin(), model.weights.end(),
                               [](double w) { return std::isfinite(w); }),
               "IntegrityOptions.model", "[" << model.intercept << ", ...]",
               "finite in every coefficient");
  GLVL_REQUIRE(std::isfinite(map_accuracy_m), "IntegrityOptions.map_accuracy_m", map_accuracy_m,
               "finite (>= 0, or negative for the default)");
  return true;
}

void Bind(Config& block, IntegrityOptions* o) {
  block.Read("min_confidence", &o->min_confidence);
  block.Read("risk", &o->risk);
  std::vector<double> model = {o->model.intercept};
  model.insert(model.end(), o->model.weights.begin(), o->model.weights.end());
  block.Read("model", &model);
  GLVL_CHECK_ARG(model.size() == kConfidenceFeatures + 1,
                 block.Where("model") << ": " << model.size() << " numbers, need "
                                      << kConfidenceFeatures + 1
                                      << " (intercept and one weight per feature)");
  o->model.intercept = model[0];
  std::copy(model.begin() + 1, model.end(), o->model.weights.begin());
}

IntegrityOptions IntegrityOptions::FromConfig(Config& config) {
  IntegrityOptions options;
  BindBlock(config, "integrity", &options);
  // The map's accuracy belongs with the map, in a block of its own.
  Config map = config.Block("map");
  map.Read("accuracy_m", &options.map_accuracy_m);
  map.CheckNoUnknownKeys();
  ThrowIfInvalid(options, map.Where());
  return options;
}

double IntegrityOptions::MapAccuracy(double map_resolution_m) const {
  return map_accuracy_m >= 0 ? map_accuracy_m : kDefaultMapAccuracyPx * map_resolution_m;
}

std::array<double, kConfidenceFeatures> ConfidenceFeatures(const FixEvidence& evidence,
                                                           int inliers) {
  const double n = std::max(inliers, 1);
  const double screen = evidence.screen_inliers;
  return {std::log(n),
          -std::min(evidence.log10_nfa, 0.0) / n,
          evidence.inlier_ratio,
          evidence.inlier_spread,
          evidence.anisotropy - 1.0,
          evidence.runner_up_inliers / n,
          screen > 0 ? evidence.screen_runner_up_inliers / screen : 0.0};
}

ConfidenceModel ConfidenceModel::Default() {
  // bench/fit_confidence.py --only xfeat-lightglue, 2026-12-17 (its "C++" line).
  return {-2.6860, {0.8124, -0.0914, 2.9872, 13.1774, -8.3490, 0.0000, -0.5927}};
}

double ConfidenceModel::Confidence(const FixEvidence& evidence, int inliers) const {
  const std::array<double, kConfidenceFeatures> x = ConfidenceFeatures(evidence, inliers);
  double logit = intercept;
  for (int i = 0; i < kConfidenceFeatures; ++i) logit += weights[i] * x[i];
  return 1.0 / (1.0 + std::exp(-logit));
}

double RadialGaussianQuantile(double probability) {
  GLVL_CHECK_ARG(probability >= 0 && probability < 1,
                 "RadialGaussianQuantile: probability " << probability << " not in [0, 1)");
  return std::sqrt(-2.0 * std::log1p(-probability));
}

double ProtectionLevel(double sigma_m, double risk) {
  GLVL_CHECK_ARG(risk > 0 && risk < 1, "ProtectionLevel: risk " << risk << " not in (0, 1)");
  // sigma_m is the 68.27% radius; the per-axis sigma is sigma_m / RadialGaussianQuantile(0.6827).
  return kProtectionTailFactor * sigma_m * RadialGaussianQuantile(1 - risk) /
         RadialGaussianQuantile(kOneSigmaProbability);
}

bool IsFalseFix(double error_m, double sigma_m) { return error_m > std::max(5.0, 3 * sigma_m); }

}  // namespace glvl
