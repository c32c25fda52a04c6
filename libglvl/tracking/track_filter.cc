#include "libglvl/tracking/track_filter.h"

#include <algorithm>
#include <cmath>

#include "libglvl/localization/integrity.h"
#include "libglvl/util/check.h"

namespace glvl {

double AxisSigma(double sigma_m) {
  return sigma_m / RadialGaussianQuantile(kOneSigmaProbability);
}

double RadialSigma(double axis_sigma) {
  return axis_sigma * RadialGaussianQuantile(kOneSigmaProbability);
}

TrackFilter::TrackFilter() : plane_(LatLon()), x_(0, 0), P_(cv::Matx22d::zeros()) {}

void TrackFilter::Reset(const LatLon& position, double sigma_m) {
  GLVL_CHECK_ARG(sigma_m > 0 && std::isfinite(sigma_m),
                 "TrackFilter::Reset: sigma_m = " << sigma_m << ", must be > 0");
  plane_ = LocalEnu(position);
  x_ = cv::Vec2d(0, 0);
  const double variance = std::pow(AxisSigma(sigma_m), 2);
  P_ = cv::Matx22d(variance, 0, 0, variance);
  initialized_ = true;
}

void TrackFilter::Move(const cv::Point2d& east_north, double sigma_m) {
  GLVL_CHECK_ARG(initialized_, "TrackFilter::Move before Reset");
  x_ += cv::Vec2d(east_north.x, east_north.y);
  const double variance = std::pow(AxisSigma(sigma_m), 2);
  P_ += cv::Matx22d(variance, 0, 0, variance);
}

double TrackFilter::Mahalanobis2(const LatLon& fix, double sigma_m) const {
  GLVL_CHECK_ARG(initialized_, "TrackFilter::Mahalanobis2 before Reset");
  const cv::Point2d z = ToPlane(fix);
  const cv::Vec2d innovation(z.x - x_[0], z.y - x_[1]);
  const double variance = std::pow(AxisSigma(sigma_m), 2);
  const cv::Matx22d S = P_ + cv::Matx22d(variance, 0, 0, variance);
  return (innovation.t() * S.inv() * innovation)(0);
}

void TrackFilter::Update(const LatLon& fix, double sigma_m) {
  GLVL_CHECK_ARG(initialized_, "TrackFilter::Update before Reset");
  const cv::Point2d z = ToPlane(fix);
  const double variance = std::pow(AxisSigma(sigma_m), 2);
  const cv::Matx22d S = P_ + cv::Matx22d(variance, 0, 0, variance);
  const cv::Matx22d K = P_ * S.inv();
  x_ += K * (cv::Vec2d(z.x, z.y) - x_);
  // Joseph form: stays symmetric and positive definite.
  const cv::Matx22d I_K = cv::Matx22d::eye() - K;
  P_ = I_K * P_ * I_K.t() + K * cv::Matx22d(variance, 0, 0, variance) * K.t();
}

LatLon TrackFilter::position() const { return FromPlane({x_[0], x_[1]}); }

double TrackFilter::sigma_m() const {
  return RadialSigma(std::sqrt(std::max(0.0, (P_(0, 0) + P_(1, 1)) / 2)));
}

cv::Point2d TrackFilter::ToPlane(const LatLon& position) const { return plane_.Forward(position); }

LatLon TrackFilter::FromPlane(const cv::Point2d& east_north) const {
  return plane_.Reverse(east_north);
}

}  // namespace glvl
