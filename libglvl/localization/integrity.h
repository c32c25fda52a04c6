// Integrity: whether a fix may be reported, and how far off it can be.
//
// Three numbers go with every fix, as with a GNSS receiver's integrity monitoring (README,
// "Integrity"):
//   confidence  the probability that the fix is right (within 5 m of the truth), from its
//               FixEvidence through a logistic model fitted on the benchmark's scenes with exact
//               truth (bench/fit_confidence.py). A fix below IntegrityOptions::min_confidence is
//               not reported: Localize() returns success = false and says why.
//   sigma_m     the 68% radius of the position error: the refined homography's covariance at the
//               frame centre (with the calibrated scale and floor of LocalizerOptions) and the
//               map's own accuracy, added in quadrature.
//   pl_m        the protection level: the radius the error exceeds with probability at most
//               IntegrityOptions::risk, for errors with sigma_m's 68% radius and the heavier tail
//               the benchmark shows (ProtectionLevel()).
#pragma once

#include <array>
#include <string>

#include "libglvl/localization/fix.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"

namespace glvl {

// The evidence as the confidence model sees it (bench/fit_confidence.py's features()):
// log(inliers), -min(log10_nfa, 0) / inliers, inlier_ratio, inlier_spread, anisotropy - 1,
// runner_up_inliers / inliers, screen_runner_up_inliers / screen_inliers (0 unscreened).
constexpr int kConfidenceFeatures = 7;
std::array<double, kConfidenceFeatures> ConfidenceFeatures(const FixEvidence& evidence,
                                                           int inliers);

// P(right) = 1 / (1 + exp(-(intercept + weights . features))).
struct ConfidenceModel {
  double intercept = 0;
  std::array<double, kConfidenceFeatures> weights{};

  // Fitted by bench/fit_confidence.py on the default preset's benchmark rows, with and without a
  // heading (395 fixes, 16 more than 5 m off).
  static ConfidenceModel Default();
  double Confidence(const FixEvidence& evidence, int inliers) const;
};

struct IntegrityOptions {
  // Fixes whose confidence is below this are rejected (`integrity.min_confidence`); 0 reports
  // every fix. The default 0.9 keeps 89% of the benchmark's fixes of the default preset and
  // every fix of its same-source scenes (bench/results/, "Integrity").
  double min_confidence = 0.9;
  // The integrity risk of pl_m (`integrity.risk`): the probability that the error exceeds it.
  double risk = 1e-3;
  // The map's absolute accuracy, the 68% radius in metres of its georeference error against the
  // world the frames see (`map.accuracy_m`): what its maker states, or what the cross-date
  // differences of the two rasters show. Negative (the default): kDefaultMapAccuracyPx pixels of
  // the map's resolution. 0 for a map the frames were rendered from.
  double map_accuracy_m = -1;
  // For a map older than the flight and from another sensor, as a user's map is: georeference,
  // building lean and change put the benchmark's cross-date fixes 3.2-3.7 map pixels off at the
  // median and 4.1-4.6 at 68% (xBD, Joplin). An orthophoto of the same flight is better (brighton:
  // 2 pixels), and a map the frames were rendered from exact: state it.
  static constexpr double kDefaultMapAccuracyPx = 4;
  // The confidence model (`integrity.model`: [intercept, 7 weights], the line
  // bench/fit_confidence.py prints, to use a model fitted on one's own flights with truth).
  ConfidenceModel model = ConfidenceModel::Default();

  bool IsValid(std::string* error) const;
  // Reads the `integrity` (min_confidence, risk, model) and `map` (accuracy_m) blocks of a full
  // config.
  static IntegrityOptions FromConfig(Config& config);
  // map_accuracy_m, or its default for a map of `map_resolution_m` metres per pixel.
  double MapAccuracy(double map_resolution_m) const;
};
// The `integrity` block's fields (libglvl/util/options.h); FromConfig() adds `map.accuracy_m`.
void Bind(Config& block, IntegrityOptions* o);

// The probability of "1 sigma": sigma_m is the radius the error stays within this often.
constexpr double kOneSigmaProbability = 0.6827;

// The radius within which a 2-D isotropic Gaussian error falls with `probability`, in units of
// its per-axis sigma: sqrt(-2 ln(1 - probability)) (Rayleigh). 1.5096 for 68.27%.
double RadialGaussianQuantile(double probability);
// The error radius exceeded with probability `risk` for an error of 68% radius `sigma_m`: the
// Gaussian's radius (2.46 sigma_m at 1e-3) times kProtectionTailFactor, because the errors have
// heavier tails than a Gaussian: 1.1% of the default preset's reported benchmark fixes lie beyond
// 2.46 sigma_m, where the Gaussian puts 0.1%, and the largest is 5.3 sigma_m (2026-12-17b). An
// overbound, as GNSS integrity uses.
double ProtectionLevel(double sigma_m, double risk);
constexpr double kProtectionTailFactor = 2.5;

// A false fix, as the benchmark counts them: a reported fix whose error exceeds max(5 m, 3 sigma):
// wrong by more than its uncertainty allows and by more than matters.
bool IsFalseFix(double error_m, double sigma_m);

}  // namespace glvl
