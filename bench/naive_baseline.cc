#include "bench/naive_baseline.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

#include "libglvl/util/timer.h"

namespace glvl::bench {

NaiveSiftBaseline::NaiveSiftBaseline(const GeoMap& map, const NaiveOptions& options)
    : map_(map), options_(options) {
  if (options.flann) {
    matcher_ = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::KDTreeIndexParams>(5),
                                                  cv::makePtr<cv::flann::SearchParams>(50));
  } else {
    matcher_ = cv::BFMatcher::create(cv::NORM_L2);
  }
  Timer timer;
  resolution_m_ = options.resolution_m;
  scale_ = resolution_m_ / map.meters_per_pixel();
  map_size_ = cv::Size(static_cast<int>(std::lround(map.width() / scale_)),
                       static_cast<int>(std::lround(map.height() / scale_)));
  const MapPatch whole = map.Read(cv::Rect(0, 0, map.width(), map.height()), map_size_);
  const cv::Mat gray = whole.Gray();
  cv::Mat mask;
  cv::erode(whole.mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options.max_map_features);
  cv::Mat descriptors;
  sift->detectAndCompute(gray, mask, keypoints_, descriptors);
  map_features_ = static_cast<long>(keypoints_.size());
  if (!descriptors.empty()) {
    matcher_->add(std::vector<cv::Mat>{descriptors});
    matcher_->train();
  }
  build_seconds_ = timer.Seconds();
}

Fix NaiveSiftBaseline::Localize(const cv::Mat& image, const FrameInput& frame) const {
  Timer timer;
  Fix fix;
  const auto fail = [&](const std::string& reason) { return fix.Fail(reason, timer.Seconds()); };
  if (map_features_ == 0) return fail("no SIFT features on the map");
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  std::optional<Camera> camera;
  if (frame.camera) camera = frame.camera->Resized(gray.cols, gray.rows);
  double resize = 1;
  if (camera && frame.meta.rel_alt_m) {
    const double mpp = *frame.meta.rel_alt_m / ((camera->fx + camera->fy) / 2);
    resize = std::min(1.0, mpp / resolution_m_);
  }
  cv::Mat scaled = gray;
  if (resize != 1) cv::resize(gray, scaled, cv::Size(), resize, resize, cv::INTER_AREA);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::SIFT::create()->detectAndCompute(scaled, cv::noArray(), keypoints, descriptors);
  if (keypoints.size() < 4) return fail("fewer than 4 SIFT features in the frame");
  std::vector<std::vector<cv::DMatch>> knn;
  matcher_->knnMatch(descriptors, knn, 2);
  std::vector<cv::Point2d> frame_points, map_points;
  const double sx = static_cast<double>(gray.cols) / scaled.cols;
  const double sy = static_cast<double>(gray.rows) / scaled.rows;
  for (const std::vector<cv::DMatch>& pair : knn) {
    if (pair.size() < 2 || !(pair[0].distance < options_.ratio * pair[1].distance)) continue;
    const cv::Point2f& p = keypoints[pair[0].queryIdx].pt;
    frame_points.push_back({(p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5});
    map_points.push_back(keypoints_[pair[0].trainIdx].pt);
  }
  fix.matches = static_cast<int>(frame_points.size());
  if (frame_points.size() < 4) {
    return fail("only " + std::to_string(frame_points.size()) + " matches pass the ratio test");
  }
  if (camera && camera->HasDistortion()) {
    const cv::Mat K(camera->K());
    std::vector<cv::Point2d> undistorted;
    cv::undistortPoints(frame_points, undistorted, K, camera->DistortionCoefficients(),
                        cv::noArray(), K);
    frame_points = undistorted;
  }
  std::vector<uchar> inliers;
  const cv::Mat H = cv::findHomography(frame_points, map_points, cv::RANSAC,
                                       options_.ransac_threshold_px, inliers);
  fix.inliers = static_cast<int>(std::count(inliers.begin(), inliers.end(), 1));
  if (H.empty() || fix.inliers < options_.min_inliers) {
    return fail("RANSAC found " + std::to_string(fix.inliers) + " inliers, need " +
                std::to_string(options_.min_inliers));
  }
  const cv::Point2d centre = camera ? cv::Point2d(camera->cx, camera->cy)
                                    : cv::Point2d((gray.cols - 1) / 2.0, (gray.rows - 1) / 2.0);
  std::vector<cv::Point2d> in = {centre}, out;
  cv::perspectiveTransform(in, out, H);
  const cv::Point2d map_pixel((out[0].x + 0.5) * scale_ - 0.5, (out[0].y + 0.5) * scale_ - 0.5);
  if (!std::isfinite(map_pixel.x) || !std::isfinite(map_pixel.y)) {
    return fail("the homography sends the frame centre to infinity");
  }
  const LatLon position = map_.PixelToWgs84(map_pixel);
  fix.success = true;
  fix.lat = position.lat;
  fix.lon = position.lon;
  fix.candidates_tried = 1;
  fix.time_s = timer.Seconds();
  return fix;
}

}  // namespace glvl::bench
