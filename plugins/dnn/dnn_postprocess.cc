#include "plugins/dnn/dnn_postprocess.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "libglvl/feature/detector.h"
#include "libglvl/util/check.h"

namespace glvl {

namespace {

// PyTorch's cubic convolution weights (A = -0.75) for taps at -1, 0, 1, 2 from floor(u).
void CubicWeights(float t, float weights[4]) {
  constexpr float A = -0.75f;
  const float t1 = t + 1, s = 1 - t;
  weights[0] = ((A * t1 - 5 * A) * t1 + 8 * A) * t1 - 4 * A;
  weights[1] = ((A + 2) * t - (A + 3)) * t * t + 1;
  weights[2] = ((A + 2) * s - (A + 3)) * s * s + 1;
  weights[3] = 1 - weights[0] - weights[1] - weights[2];
}

}  // namespace

cv::Mat KeypointProbability(const cv::Mat& semi, int cell, cv::Size image_size) {
  GLVL_CHECK(semi.dims == 3 && semi.type() == CV_32F && semi.size[0] == cell * cell + 1);
  const int channels = semi.size[0], rows = semi.size[1], cols = semi.size[2];
  const int positions = cell * cell;
  cv::Mat full(rows * cell, cols * cell, CV_32F);
  std::vector<const float*> planes(channels);
  for (int c = 0; c < channels; ++c) planes[c] = semi.ptr<float>(c);
  std::vector<float> values(channels);
  for (int r = 0; r < rows; ++r) {
    for (int q = 0; q < cols; ++q) {
      const int offset = r * cols + q;
      float top = -std::numeric_limits<float>::infinity();
      for (int c = 0; c < channels; ++c) top = std::max(top, planes[c][offset]);
      double sum = 0;
      for (int c = 0; c < channels; ++c) sum += values[c] = std::exp(planes[c][offset] - top);
      const float scale = static_cast<float>(1.0 / sum);
      for (int k = 0; k < positions; ++k) {
        full.at<float>(r * cell + k / cell, q * cell + k % cell) = values[k] * scale;
      }
    }
  }
  const cv::Rect inside(0, 0, std::min(image_size.width, full.cols),
                        std::min(image_size.height, full.rows));
  return full(inside).clone();
}

cv::Mat SampleMap(const cv::Mat& map, const std::vector<cv::Point2f>& points, int stride,
                  DnnSampling sampling) {
  GLVL_CHECK(map.dims == 3 && map.type() == CV_32F);
  const int channels = map.size[0], rows = map.size[1], cols = map.size[2];
  const std::size_t plane = static_cast<std::size_t>(rows) * cols;
  const float* data = map.ptr<float>();
  cv::Mat out = cv::Mat::zeros(static_cast<int>(points.size()), channels, CV_32F);
  const int taps = sampling == DnnSampling::kBicubic ? 4 : 2;
  for (int i = 0; i < out.rows; ++i) {
    const float u = (points[i].x + 0.5f) / stride - 0.5f;
    const float v = (points[i].y + 0.5f) / stride - 0.5f;
    const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
    float wu[4], wv[4];
    int first_u = u0, first_v = v0;
    if (sampling == DnnSampling::kBicubic) {
      CubicWeights(u - u0, wu);
      CubicWeights(v - v0, wv);
      first_u = u0 - 1;
      first_v = v0 - 1;
    } else {
      wu[1] = u - u0, wu[0] = 1 - wu[1];
      wv[1] = v - v0, wv[0] = 1 - wv[1];
    }
    float* row = out.ptr<float>(i);
    for (int a = 0; a < taps; ++a) {
      const int y = first_v + a;
      if (y < 0 || y >= rows || wv[a] == 0) continue;
      for (int b = 0; b < taps; ++b) {
        const int x = first_u + b;
        if (x < 0 || x >= cols || wu[b] == 0) continue;
        const float weight = wv[a] * wu[b];
        const float* tap = data + static_cast<std::size_t>(y) * cols + x;
        for (int c = 0; c < channels; ++c) row[c] += weight * tap[c * plane];
      }
    }
  }
  return out;
}

Features DetectDnnFeatures(const DnnOutputs& outputs, const DnnModelSpec& spec,
                           const DnnDetection& detection, const cv::Mat& mask) {
  const cv::Size size = outputs.image_size;
  const cv::Mat probability = KeypointProbability(outputs.semi, spec.cell, size);
  cv::Mat local_max;  // a new buffer: dilate() into a header of `probability` would be in place
  if (detection.nms_radius > 0) {
    const int side = 2 * detection.nms_radius + 1;
    cv::dilate(probability, local_max,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)));
  } else {
    local_max = probability;
  }
  const float threshold = static_cast<float>(detection.threshold);
  std::vector<cv::Point2f> points;
  std::vector<float> scores;
  for (int y = 0; y < probability.rows; ++y) {
    const float* p = probability.ptr<float>(y);
    const float* m = local_max.ptr<float>(y);
    for (int x = 0; x < probability.cols; ++x) {
      if (p[x] > threshold && p[x] == m[x]) {
        points.emplace_back(static_cast<float>(x), static_cast<float>(y));
        scores.push_back(p[x]);
      }
    }
  }
  if (!outputs.heatmap.empty() && !points.empty()) {
    const cv::Mat reliability =
        SampleMap(outputs.heatmap, points, spec.cell, DnnSampling::kBilinear);
    for (std::size_t i = 0; i < points.size(); ++i) scores[i] *= reliability.at<float>(i);
  }
  // FinishDetection() selects and orders; each candidate carries its index in place of a
  // descriptor, so that descriptors are sampled only for the keypoints it keeps.
  std::vector<cv::KeyPoint> candidates;
  cv::Mat index(static_cast<int>(points.size()), 1, CV_32F);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!(scores[i] > 0)) continue;
    index.at<float>(static_cast<int>(candidates.size())) = static_cast<float>(i);
    candidates.emplace_back(points[i], static_cast<float>(spec.cell), -1.f, scores[i]);
  }
  index = index.rowRange(0, static_cast<int>(candidates.size()));
  const Features kept =
      FinishDetection(candidates, index, DescriptorNorm::kL2, size, mask, detection.max_features);
  std::vector<cv::Point2f> kept_points;
  for (const cv::KeyPoint& keypoint : kept.keypoints) kept_points.push_back(keypoint.pt);

  cv::Mat desc = outputs.desc;
  if (spec.normalize_dense) {
    desc = outputs.desc.clone();  // the outputs are shared with the model's cache
    const int channels = desc.size[0];
    const int cells = desc.size[1] * desc.size[2];
    float* data = desc.ptr<float>();
    for (int i = 0; i < cells; ++i) {
      double sum = 0;
      for (int c = 0; c < channels; ++c) sum += double(data[c * cells + i]) * data[c * cells + i];
      const float scale = static_cast<float>(1.0 / std::max(std::sqrt(sum), 1e-12));
      for (int c = 0; c < channels; ++c) data[c * cells + i] *= scale;
    }
  }
  Features features;
  features.norm = DescriptorNorm::kL2;
  features.keypoints = kept.keypoints;
  features.descriptors = SampleMap(desc, kept_points, spec.cell, spec.descriptor_sampling);
  for (int row = 0; row < features.descriptors.rows; ++row) {
    cv::Mat descriptor = features.descriptors.row(row);
    const double norm = cv::norm(descriptor);
    if (norm > 0) descriptor *= 1.0 / norm;
  }
  return features;
}

cv::Mat GemDescriptor(const cv::Mat& map, double p) {
  GLVL_CHECK(map.dims == 3 && map.type() == CV_32F && map.total() > 0);
  const int channels = map.size[0];
  const cv::Mat flat(channels, map.size[1] * map.size[2], CV_32F,
                     const_cast<float*>(map.ptr<float>()));
  cv::Mat clamped = cv::max(flat, 1e-6);
  cv::Mat powered;
  cv::pow(clamped, p, powered);
  cv::Mat mean;
  cv::reduce(powered, mean, 1, cv::REDUCE_AVG, CV_64F);
  cv::Mat descriptor(1, channels, CV_32F);
  for (int c = 0; c < channels; ++c) {
    descriptor.at<float>(c) = static_cast<float>(std::pow(mean.at<double>(c), 1.0 / p));
  }
  const double norm = cv::norm(descriptor);
  if (norm > 0) descriptor /= norm;
  return descriptor;
}

std::vector<cv::DMatch> LightGlueAssign(const cv::Mat& sim, const cv::Mat& z0, const cv::Mat& z1,
                                        double min_confidence) {
  GLVL_CHECK_ARG(sim.type() == CV_32F && sim.dims == 2 && z0.type() == CV_32F &&
                     z1.type() == CV_32F && z0.total() == static_cast<std::size_t>(sim.rows) &&
                     z1.total() == static_cast<std::size_t>(sim.cols),
                 "LightGlueAssign: expected sim N0 x N1, z0 N0 x 1 and z1 N1 x 1, all CV_32F; got "
                     << sim.rows << " x " << sim.cols << ", " << z0.total() << ", "
                     << z1.total());
  const int rows = sim.rows, cols = sim.cols;
  if (rows == 0 || cols == 0) return {};
  const auto log_sigmoid = [](double x) {
    return x >= 0 ? -std::log1p(std::exp(-x)) : x - std::log1p(std::exp(x));
  };
  // Log-sum-exp of every row and every column of sim.
  std::vector<double> row_max(rows, -std::numeric_limits<double>::infinity());
  std::vector<double> col_max(cols, -std::numeric_limits<double>::infinity());
  for (int i = 0; i < rows; ++i) {
    const float* s = sim.ptr<float>(i);
    for (int j = 0; j < cols; ++j) {
      row_max[i] = std::max(row_max[i], static_cast<double>(s[j]));
      col_max[j] = std::max(col_max[j], static_cast<double>(s[j]));
    }
  }
  std::vector<double> row_sum(rows, 0.0), col_sum(cols, 0.0);
  for (int i = 0; i < rows; ++i) {
    const float* s = sim.ptr<float>(i);
    for (int j = 0; j < cols; ++j) {
      row_sum[i] += std::exp(s[j] - row_max[i]);
      col_sum[j] += std::exp(s[j] - col_max[j]);
    }
  }
  std::vector<double> row_term(rows), col_term(cols);
  for (int i = 0; i < rows; ++i) {
    row_term[i] = log_sigmoid(z0.at<float>(i)) - row_max[i] - std::log(row_sum[i]);
  }
  for (int j = 0; j < cols; ++j) {
    col_term[j] = log_sigmoid(z1.at<float>(j)) - col_max[j] - std::log(col_sum[j]);
  }
  // s_ij = 2 sim_ij + row_term_i + col_term_j; the best j of each row and i of each column.
  std::vector<int> best_col(rows, 0), best_row(cols, 0);
  std::vector<double> best_col_score(rows, -std::numeric_limits<double>::infinity());
  std::vector<double> best_row_score(cols, -std::numeric_limits<double>::infinity());
  for (int i = 0; i < rows; ++i) {
    const float* s = sim.ptr<float>(i);
    for (int j = 0; j < cols; ++j) {
      const double score = 2.0 * s[j] + row_term[i] + col_term[j];
      if (score > best_col_score[i]) best_col_score[i] = score, best_col[i] = j;
      if (score > best_row_score[j]) best_row_score[j] = score, best_row[j] = i;
    }
  }
  std::vector<cv::DMatch> matches;
  for (int i = 0; i < rows; ++i) {
    const int j = best_col[i];
    const double probability = std::exp(best_col_score[i]);
    if (best_row[j] == i && probability > min_confidence) {
      matches.emplace_back(i, j, static_cast<float>(1.0 - probability));
    }
  }
  std::sort(matches.begin(), matches.end(), [](const cv::DMatch& a, const cv::DMatch& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.queryIdx != b.queryIdx) return a.queryIdx < b.queryIdx;
    return a.trainIdx < b.trainIdx;
  });
  return matches;
}

}  // namespace glvl
