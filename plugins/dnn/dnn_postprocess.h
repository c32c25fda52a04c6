// The post-processing of the "dnn" plugin: from a model's raw maps (DnnOutputs) to keypoints,
// descriptors and a global descriptor, and from a LightGlue graph's raw scores to matches. The
// graph contract (plugins/dnn/README.md) puts all of it in C++, so that one implementation serves
// every model and the ONNX graphs stay loadable by OpenCV 4.6 (no TopK, GridSample or reshapes).
//
// Pixel convention: a keypoint at (x, y) is the centre of pixel (x, y) (OpenCV's). A map of stride
// s (cell) is sampled at ((x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5), cell centres, as PyTorch's
// grid_sample with align_corners = false; taps outside the map count as zero (its zero padding).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "libglvl/feature/features.h"
#include "plugins/dnn/dnn_model.h"

namespace glvl {

// The keypoint probability of every pixel of an image of `image_size`: per cell, the softmax over
// the cell * cell + 1 logits of `semi` (C x rows x cols, dustbin last), dustbin dropped, the 64
// cell positions put back row-major into the cell (depth-to-space). CV_32F of `image_size`
// (cells beyond the image cropped).
cv::Mat KeypointProbability(const cv::Mat& semi, int cell, cv::Size image_size);

// Samples `map` (C x rows x cols, CV_32F, of stride `stride`) at image points: one CV_32F row of
// C values per point.
cv::Mat SampleMap(const cv::Mat& map, const std::vector<cv::Point2f>& points, int stride,
                  DnnSampling sampling);

// The post-processing parameters of detection.
struct DnnDetection {
  double threshold = 0.015;  // keypoint probability to exceed
  int nms_radius = 4;        // (2 r + 1)^2 max filter; 0: none
  int max_features = 0;      // 0 keeps all
};

// Keypoints and descriptors from `outputs`: probability map (KeypointProbability), NMS (a pixel
// is kept when it equals the maximum of its window and exceeds the threshold), score =
// probability, times the bilinearly sampled heatmap when the model has one (XFeat's score), the
// mask and the max_features strongest via FinishDetection(), then descriptors sampled from desc
// (spec.descriptor_sampling, after per-cell L2 normalisation when spec.normalize_dense) and
// L2-normalised. DescriptorNorm::kL2, CV_32F, spec.descriptor_dim columns.
Features DetectDnnFeatures(const DnnOutputs& outputs, const DnnModelSpec& spec,
                           const DnnDetection& detection, const cv::Mat& mask);

// Generalised-mean (GeM) pooling of `map` (C x rows x cols; values clamped to >= 1e-6), then L2
// normalisation: a 1 x C CV_32F row of (mean of x^p)^(1/p) per channel. `map` must not be empty.
cv::Mat GemDescriptor(const cv::Mat& map, double p);

// LightGlue's match assignment (kornia's sigmoid_log_double_softmax and filter_matches) from one
// layer's similarity `sim` (N0 x N1) and matchability logits `z0` (N0 x 1) and `z1` (N1 x 1), all
// CV_32F: the log assignment
//   s_ij = log_softmax over j of sim_ij + log_softmax over i of sim_ij
//          + log sigmoid(z0_i) + log sigmoid(z1_j),
// and the pairs (i, j) that are each other's best (the first on ties) with a probability
// exp(s_ij) above `min_confidence`, as DMatch(i, j, distance = 1 - probability) sorted by
// distance, then i, then j.
std::vector<cv::DMatch> LightGlueAssign(const cv::Mat& sim, const cv::Mat& z0, const cv::Mat& z1,
                                        double min_confidence);

}  // namespace glvl
