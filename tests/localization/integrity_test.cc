#include "libglvl/localization/integrity.h"

#include <cmath>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("Integrity: the radial Gaussian quantile and the protection level", "[localization]") {
  // Rayleigh: P(r <= q sigma) = 1 - exp(-q^2 / 2).
  CHECK(RadialGaussianQuantile(0) == 0);
  CHECK(RadialGaussianQuantile(1 - std::exp(-0.5)) == Approx(1.0));
  CHECK(RadialGaussianQuantile(kOneSigmaProbability) == Approx(1.5152).epsilon(1e-4));
  CHECK(RadialGaussianQuantile(1 - 1e-3) == Approx(std::sqrt(2 * std::log(1e3))));
  // pl = tail factor * sigma_m * q(1 - risk) / q(68.27%): 2.5 * 3.7169 / 1.5152 = 6.133.
  CHECK(ProtectionLevel(1.0, 1e-3) == Approx(6.133).epsilon(1e-3));
  CHECK(ProtectionLevel(2.0, 1e-3) == Approx(2 * ProtectionLevel(1.0, 1e-3)));
  CHECK(ProtectionLevel(1.0, 1e-7) > ProtectionLevel(1.0, 1e-3));
  GLVL_CHECK_THROWS(ProtectionLevel(1.0, 0), std::invalid_argument, "risk 0 not in (0, 1)");
  GLVL_CHECK_THROWS(RadialGaussianQuantile(1), std::invalid_argument, "probability 1");
}

FixEvidence GoodEvidence() {
  FixEvidence e;
  e.log10_nfa = -200;
  e.inlier_ratio = 0.5;
  e.inlier_spread = 0.4;
  e.anisotropy = 1.02;
  e.runner_up_inliers = 10;
  e.screen_inliers = 80;
  e.screen_runner_up_inliers = 20;
  return e;
}

TEST_CASE("Integrity: confidence is the logistic of the evidence features", "[localization]") {
  const FixEvidence e = GoodEvidence();
  const auto x = ConfidenceFeatures(e, 100);
  CHECK(x[0] == Approx(std::log(100.0)));
  CHECK(x[1] == Approx(2.0));  // -log10 NFA per inlier
  CHECK(x[2] == 0.5);
  CHECK(x[3] == 0.4);
  CHECK(x[4] == Approx(0.02));
  CHECK(x[5] == Approx(0.1));
  CHECK(x[6] == Approx(0.25));
  FixEvidence unscreened = e;
  unscreened.screen_inliers = 0;
  unscreened.log10_nfa = 3;  // not meaningful: no credit
  CHECK(ConfidenceFeatures(unscreened, 100)[6] == 0);
  CHECK(ConfidenceFeatures(unscreened, 100)[1] == 0);

  ConfidenceModel model;
  model.intercept = -1;
  model.weights = {0, 0, 0, 10, 0, 0, 0};  // logit = -1 + 10 * spread = 3
  CHECK(model.Confidence(e, 100) == Approx(1 / (1 + std::exp(-3.0))));

  // The default model: evidence of a clean fit is trusted, a bunched or stretched one is not.
  const ConfidenceModel fitted = ConfidenceModel::Default();
  CHECK(fitted.Confidence(e, 100) > 0.95);
  FixEvidence bunched = e;
  bunched.inlier_spread = 0.02;
  bunched.inlier_ratio = 0.1;
  CHECK(fitted.Confidence(bunched, 15) < 0.5);
  FixEvidence marginal = e;  // 30 inliers, a quarter of the matches, over 15% of the frame
  marginal.inlier_ratio = 0.25;
  marginal.inlier_spread = 0.15;
  marginal.log10_nfa = -60;
  CHECK(fitted.Confidence(marginal, 30) > 0.85);
  FixEvidence stretched = marginal;  // the same, stretched as a fit to chance matches is
  stretched.anisotropy = 1.3;
  CHECK(fitted.Confidence(stretched, 30) < 0.6);
}

TEST_CASE("Integrity: options come from the integrity and map blocks", "[localization]") {
  Config config = Config::Parse(
      "integrity: {min_confidence: 0.5, risk: 1.0e-5}\nmap: {accuracy_m: 3.5}\n", "run.yaml");
  const IntegrityOptions options = IntegrityOptions::FromConfig(config);
  CHECK(options.min_confidence == 0.5);
  CHECK(options.risk == 1e-5);
  CHECK(options.MapAccuracy(0.5) == 3.5);
  CHECK(options.model.intercept == ConfidenceModel::Default().intercept);
  // Defaults written back; the map accuracy from the resolution when not stated.
  Config empty;
  const IntegrityOptions defaults = IntegrityOptions::FromConfig(empty);
  CHECK(defaults.MapAccuracy(0.5) == IntegrityOptions::kDefaultMapAccuracyPx * 0.5);
  CHECK(empty.ToYaml().find("min_confidence: 0.9") != std::string::npos);
  CHECK(empty.ToYaml().find("model:") != std::string::npos);
  // A model of one's own, and bad values named.
  Config own = Config::Parse("integrity: {model: [1, 0, 0, 0, 0, 0, 0, 2]}\n", "run.yaml");
  CHECK(IntegrityOptions::FromConfig(own).model.weights[6] == 2);
  Config short_model = Config::Parse("integrity: {model: [1, 2]}\n", "run.yaml");
  GLVL_CHECK_THROWS(IntegrityOptions::FromConfig(short_model), std::invalid_argument,
                    "run.yaml: integrity.model: 2 numbers, need 8");
  Config high = Config::Parse("integrity: {min_confidence: 1.5}\n", "run.yaml");
  GLVL_CHECK_THROWS(IntegrityOptions::FromConfig(high), std::invalid_argument,
                    "IntegrityOptions.min_confidence = 1.5, must be in [0, 1)");
  Config typo = Config::Parse("map: {accuracy: 2}\n", "run.yaml");
  GLVL_CHECK_THROWS(IntegrityOptions::FromConfig(typo), std::invalid_argument,
                    "map: unknown key 'accuracy'; known keys: accuracy_m");
}

}  // namespace
}  // namespace glvl
