#include "bench/matcher_table.h"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libglvl/estimators/homography.h"
#include "libglvl/estimators/homography_refinement.h"
#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/util/check.h"
#include "libglvl/util/config.h"
#include "libglvl/util/options.h"
#include "libglvl/util/progress.h"
#include "libglvl/util/timer.h"
#include "plugins/builtin_plugins.h"

namespace glvl::bench {
namespace {

namespace fs = std::filesystem;

// SRIF's gt_N.txt: the 2 x 3 similarity taking pairN_1 pixels to pairN_2 pixels. It fits the
// inliers of SIFT homographies best in OpenCV's pixel convention (0-based pixel centres), as
// given; in MATLAB's 1-based one they sit about 1 px further off.
cv::Matx33d ReadSrifTruth(const std::string& path) {
  std::ifstream in(path);
  cv::Matx33d t = cv::Matx33d::eye();
  for (int i = 0; i < 6; ++i) {
    GLVL_CHECK_IO(in >> t(i / 3, i % 3), path << ": expected a 2 x 3 matrix");
  }
  return t;
}

// One 2-column double variable of a MATLAB file (libmatio), as points.
std::vector<cv::Point2d> ReadMatPoints(mat_t* file, const char* name, const std::string& path) {
  matvar_t* var = Mat_VarRead(file, name);
  GLVL_CHECK_IO(var != nullptr, path << ": no variable '" << name << "'");
  std::vector<cv::Point2d> points;
  const bool ok = var->class_type == MAT_C_DOUBLE && var->rank == 2 && var->dims[1] == 2;
  if (ok) {
    const double* data = static_cast<const double*>(var->data);
    const std::size_t n = var->dims[0];
    // Column-major; MATLAB's pixel centres are 1-based.
    for (std::size_t i = 0; i < n; ++i) points.emplace_back(data[i] - 1, data[n + i] - 1);
  }
  Mat_VarFree(var);
  GLVL_CHECK_IO(ok, path << ": '" << name << "' is not an N x 2 double matrix");
  return points;
}

// Akagi's N_h_matrix.mat holds the control points, mp in the drone image and fp in the satellite
// patch (MATLAB's cpselect); the truth is the homography fitted to all of them (least squares,
// as fitgeotrans(mp, fp, 'projective')).
cv::Matx33d ReadAkagiTruth(const std::string& path) {
  mat_t* file = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  GLVL_CHECK_IO(file != nullptr, "cannot open '" << path << "' (MATLAB file)");
  std::vector<cv::Point2d> moving, fixed;
  try {
    moving = ReadMatPoints(file, "mp", path);
    fixed = ReadMatPoints(file, "fp", path);
  } catch (...) {
    Mat_Close(file);
    throw;
  }
  Mat_Close(file);
  GLVL_CHECK_IO(moving.size() == fixed.size() && moving.size() >= 4,
                path << ": " << moving.size() << " and " << fixed.size() << " control points");
  const cv::Mat h = cv::findHomography(moving, fixed, 0);
  GLVL_CHECK_IO(!h.empty(), path << ": the control points fit no homography");
  return cv::Matx33d(h);
}

cv::Mat ReadGray(const std::string& path) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  GLVL_CHECK_IO(!image.empty(), "cannot read image '" << path << "'");
  return image;
}

// The prior view of image0: scaled by the truth's scale at its centre (cv::resize, INTER_AREA,
// as the localizer scales a frame) and, when `turn`, turned by its rotation there on a canvas that
// holds all of it (as Localizer turns a frame for a learned detector). Returns canvas pixels <-
// image0 pixels.
cv::Matx33d PriorView(const cv::Mat& image0, const cv::Matx33d& truth, bool turn, cv::Mat* canvas,
                      cv::Mat* mask) {
  const cv::Point2d centre((image0.cols - 1) / 2.0, (image0.rows - 1) / 2.0);
  const double scale = std::sqrt(std::abs(cv::determinant(HomographyJacobian(truth, centre))));
  cv::Mat scaled;
  cv::resize(image0, scaled, cv::Size(), scale, scale,
             scale < 1 ? cv::INTER_AREA : cv::INTER_CUBIC);
  const double sx = static_cast<double>(scaled.cols) / image0.cols;
  const double sy = static_cast<double>(scaled.rows) / image0.rows;
  const cv::Matx33d scaled_from_image(sx, 0, 0.5 * sx - 0.5, 0, sy, 0.5 * sy - 0.5, 0, 0, 1);
  const double angle = turn ? ImageRotationDeg(truth, centre) : 0;
  const cv::Point2f middle((scaled.cols - 1) / 2.0f, (scaled.rows - 1) / 2.0f);
  cv::Mat m = cv::getRotationMatrix2D(middle, -angle, 1.0);
  const cv::Rect2f bounds = cv::RotatedRect(middle, scaled.size(), angle).boundingRect2f();
  const cv::Size size(std::max(1, cvCeil(bounds.width)), std::max(1, cvCeil(bounds.height)));
  m.at<double>(0, 2) += (size.width - 1) / 2.0 - middle.x;
  m.at<double>(1, 2) += (size.height - 1) / 2.0 - middle.y;
  cv::warpAffine(scaled, *canvas, m, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::mean(scaled));
  cv::warpAffine(cv::Mat(scaled.size(), CV_8U, cv::Scalar(255)), *mask, m, size,
                 cv::INTER_NEAREST);
  cv::erode(*mask, *mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  const cv::Matx33d canvas_from_scaled(m.at<double>(0, 0), m.at<double>(0, 1), m.at<double>(0, 2),
                                       m.at<double>(1, 0), m.at<double>(1, 1), m.at<double>(1, 2),
                                       0, 0, 1);
  return canvas_from_scaled * scaled_from_image;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

// The mean distance of image0's corners mapped by `estimate` and by `truth`.
double CornerError(const cv::Matx33d& estimate, const cv::Matx33d& truth, cv::Size size) {
  const cv::Point2d corners[4] = {{-0.5, -0.5},
                                  {size.width - 0.5, -0.5},
                                  {size.width - 0.5, size.height - 0.5},
                                  {-0.5, size.height - 0.5}};
  double sum = 0;
  for (const cv::Point2d& c : corners) {
    const cv::Point2d a = ApplyHomography(estimate, c), b = ApplyHomography(truth, c);
    const double d = cv::norm(a - b);
    if (!std::isfinite(d)) return std::numeric_limits<double>::infinity();
    sum += d;
  }
  return sum / 4;
}

// The matches of one pair as point pairs in image0 and image1 pixels.
struct PairMatches {
  std::vector<cv::Point2d> points0, points1;
};

// glvl's detector and matcher of a preset on the prior view of image0 and on image1.
PairMatches MatchWithPreset(const Detector& detector, const Matcher& matcher, const cv::Mat& image0,
                            const cv::Mat& image1, const cv::Matx33d& truth) {
  cv::Mat canvas, mask;
  const cv::Matx33d view = PriorView(image0, truth, !detector.RotationInvariant(), &canvas, &mask);
  const Features f0 = detector.Detect(canvas, mask);
  const Features f1 = detector.Detect(image1);
  const cv::Matx33d back = view.inv();
  PairMatches out;
  for (const cv::DMatch& m : matcher.Match(f0, f1)) {
    const cv::Point2f& p = f0.keypoints[m.queryIdx].pt;
    out.points0.push_back(ApplyHomography(back, cv::Point2d(p.x, p.y)));
    out.points1.push_back(f1.keypoints[m.trainIdx].pt);
  }
  return out;
}

// The naive OpenCV baseline on the scaled image0 (SIFT is rotation invariant).
PairMatches MatchNaive(const cv::Mat& image0, const cv::Mat& image1, const cv::Matx33d& truth) {
  cv::Mat canvas, mask;
  const cv::Matx33d view = PriorView(image0, truth, false, &canvas, &mask);
  const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> k0, k1;
  cv::Mat d0, d1;
  sift->detectAndCompute(canvas, mask, k0, d0);
  sift->detectAndCompute(image1, cv::noArray(), k1, d1);
  PairMatches out;
  if (k0.size() < 2 || k1.size() < 2) return out;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(d0, d1, knn, 2);
  const cv::Matx33d back = view.inv();
  for (const auto& pair : knn) {
    if (pair.size() < 2 || pair[0].distance >= 0.8f * pair[1].distance) continue;
    const cv::Point2f& p = k0[pair[0].queryIdx].pt;
    out.points0.push_back(ApplyHomography(back, cv::Point2d(p.x, p.y)));
    out.points1.push_back(k1[pair[0].trainIdx].pt);
  }
  return out;
}

}  // namespace

std::vector<PairSet> MatcherPairSets(const SuiteOptions& options) {
  std::vector<PairSet> sets;
  const std::string srif = options.data + "/crossdate/srif_optical";
  if (fs::is_directory(srif)) {
    PairSet set;
    set.name = "srif";
    for (int n = 1; fs::exists(srif + "/gt_" + std::to_string(n) + ".txt"); ++n) {
      const std::string id = std::to_string(n);
      ImagePair pair{id, srif + "/pair" + id + "_1.jpg", srif + "/pair" + id + "_2.jpg",
                     ReadSrifTruth(srif + "/gt_" + id + ".txt")};
      set.pairs.push_back(pair);
    }
    set.description = GLVL_MESSAGE(
        set.pairs.size() << " multi-date aerial pairs (SRIF optical-optical: construction, "
                            "shadows, rotation and scale), the similarity of gt_N.txt; "
                            "pairN_1 -> pairN_2 (512 px)");
    if (!set.pairs.empty()) sets.push_back(set);
  }
  const std::string akagi = options.data + "/crossdate/akagi/dlk_data";
  if (fs::is_directory(akagi)) {
    PairSet set;
    set.name = "akagi";
    std::string incomplete;  // pairs with truth but an image missing (the shared copy lacks 44_sat)
    for (int n = 0; n < 1000; ++n) {
      const std::string id = std::to_string(n);
      const std::string mat = akagi + "/" + id + "_h_matrix.mat";
      if (!fs::exists(mat)) continue;
      const std::string uav = akagi + "/" + id + "_uav.jpg", sat = akagi + "/" + id + "_sat.jpg";
      if (!fs::exists(uav) || !fs::exists(sat)) {
        incomplete += (incomplete.empty() ? "" : ", ") + id;
        continue;
      }
      set.pairs.push_back({id, uav, sat, ReadAkagiTruth(mat)});
    }
    set.description = GLVL_MESSAGE(
        set.pairs.size() << " real drone frames (winter) against satellite patches (summer), "
                            "192 x 192 px; the homography of 7-21 manual control points (about "
                            "2 px)"
                         << (incomplete.empty() ? ""
                                                : "; left out, an image missing: pair " +
                                                      incomplete));
    if (!set.pairs.empty()) sets.push_back(set);
  }
  return sets;
}

std::vector<Method> MatcherMethods() {
  std::vector<Method> methods;
  for (const Method& method : Methods()) {
    // One row per detector + matcher: the presets with retrieval (their exhaustive twins and the
    // variants match alike) and the naive baseline with exact neighbours.
    const bool preset = !method.preset.empty() && method.overrides.empty() &&
                        method.retrieval && method.altitude && method.heading;
    if (preset || method.name == "naive-sift") methods.push_back(method);
  }
  return methods;
}

MatcherRow RunMatcherRow(const PairSet& set, const Method& method) {
  RegisterBuiltinPlugins();
  MatcherRow row;
  row.set = set.name;
  row.method = method.name;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<Matcher> matcher;
  RansacOptions ransac;
  if (!method.naive) {
    Config config = MethodConfig(method);
    Config detector_block = config.Block("detector");
    detector = DetectorRegistry().Create(detector_block);
    Config matcher_block = config.Block("matcher");
    matcher = MatcherRegistry().Create(matcher_block);
    Config ransac_block = config.Block("ransac");
    ransac = RansacOptions::FromConfig(ransac_block);
  }
  std::vector<double> corner_errors, times;
  long matches = 0, correct = 0;
  int solved5 = 0, solved10 = 0;
  ProgressBar bar(std::cerr, "matcher table " + set.name + " / " + method.name,
                  ProgressBar::IsTerminal(2));
  for (std::size_t i = 0; i < set.pairs.size(); ++i) {
    bar.Update(i, set.pairs.size());
    const ImagePair& pair = set.pairs[i];
    const cv::Mat image0 = ReadGray(pair.image0), image1 = ReadGray(pair.image1);
    Timer timer;
    const PairMatches found =
        method.naive ? MatchNaive(image0, image1, pair.truth)
                     : MatchWithPreset(*detector, *matcher, image0, image1, pair.truth);
    double error = std::numeric_limits<double>::infinity();
    if (method.naive) {
      if (found.points0.size() >= 4) {
        const cv::Mat h = cv::findHomography(found.points0, found.points1, cv::RANSAC, 3.0);
        if (!h.empty()) error = CornerError(cv::Matx33d(h), pair.truth, image0.size());
      }
    } else {
      const HomographyReport report = EstimateHomography(found.points0, found.points1, ransac);
      if (report.success) {
        error = CornerError(report.target_from_source, pair.truth, image0.size());
      }
    }
    times.push_back(timer.Seconds());
    matches += static_cast<long>(found.points0.size());
    for (std::size_t m = 0; m < found.points0.size(); ++m) {
      correct += cv::norm(ApplyHomography(pair.truth, found.points0[m]) - found.points1[m]) <=
                 kCorrectPx;
    }
    corner_errors.push_back(error);
    solved5 += error <= 5;
    solved10 += error <= 10;
  }
  bar.Update(set.pairs.size(), set.pairs.size());
  bar.Finish();
  const double n = std::max<double>(1, set.pairs.size());
  row.pairs = static_cast<int>(set.pairs.size());
  row.matches_mean = matches / n;
  row.correct_mean = correct / n;
  row.precision_pct = matches > 0 ? 100.0 * correct / matches : 0;
  row.solved_5px_pct = 100.0 * solved5 / n;
  row.solved_10px_pct = 100.0 * solved10 / n;
  row.corner_error_median_px = Median(corner_errors);
  row.time_median_s = Median(times);
  for (double error : corner_errors) row.corner_errors_px.push_back(std::min(error, 1e9));
  return row;
}

void Bind(Config& block, MatcherRow* row) {
  block.Read("set", &row->set);
  block.Read("method", &row->method);
  block.Read("pairs", &row->pairs);
  block.Read("matches_mean", &row->matches_mean);
  block.Read("correct_mean", &row->correct_mean);
  block.Read("precision_pct", &row->precision_pct);
  block.Read("solved_5px_pct", &row->solved_5px_pct);
  block.Read("solved_10px_pct", &row->solved_10px_pct);
  block.Read("corner_error_median_px", &row->corner_error_median_px);
  block.Read("time_median_s", &row->time_median_s);
  block.Read("corner_errors_px", &row->corner_errors_px);
}

void SaveMatcherRow(const MatcherRow& row, const std::string& path) {
  MatcherRow saved = row;
  // YAML has no infinity that yaml-cpp reads back as a double: a median past every fit is 1e9.
  saved.corner_error_median_px = std::min(row.corner_error_median_px, 1e9);
  WriteOptions(saved).Save(path);
}

MatcherRow LoadMatcherRow(const std::string& path) {
  Config config = Config::Load(path);
  MatcherRow row;
  Bind(config, &row);
  return row;
}

}  // namespace glvl::bench
