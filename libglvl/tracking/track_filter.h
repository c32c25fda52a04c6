// TrackFilter: a Kalman filter of a drone's ground position, in a local tangent plane.
//
// The state is the position (east, north) in metres in a GeographicLib LocalCartesian plane
// (LocalEnu) whose origin is where the track started, with its 2 x 2 covariance. A motion (the
// frame-to-frame odometry, or a guess when there is none) moves it and adds its noise; a map fix
// updates it by its own sigma. Everything is linear in that plane, so this is the plain Kalman
// filter; over the few kilometres of a flight the plane's distortion is far below a pixel.
//
// Sigmas in and out are 68% radii in metres, as Fix::sigma_m: for an isotropic Gaussian the
// per-axis standard deviation times RadialGaussianQuantile(0.6827) (1.515).
#pragma once

#include <opencv2/core.hpp>

#include "libglvl/georef/geodesy.h"

namespace glvl {

class TrackFilter {
 public:
  // An uninitialised filter (initialized() false): Reset() starts it.
  TrackFilter();

  bool initialized() const { return initialized_; }
  // Starts the track at `position` with uncertainty `sigma_m`; the plane's origin goes there.
  void Reset(const LatLon& position, double sigma_m);
  // Moves the estimate by `east_north` metres and adds an isotropic noise of `sigma_m`.
  void Move(const cv::Point2d& east_north, double sigma_m);
  // The squared Mahalanobis distance of a fix from the estimate: the innovation over the sum of
  // the estimate's and the fix's covariances. Chi-square with 2 degrees of freedom when both are
  // right.
  double Mahalanobis2(const LatLon& fix, double sigma_m) const;
  // The Kalman update with a fix of uncertainty `sigma_m`.
  void Update(const LatLon& fix, double sigma_m);

  LatLon position() const;
  // The 68% radius of the estimate (from the covariance's trace, as Localizer's sigma_m).
  double sigma_m() const;
  // East and north in metres of `position` in the filter's plane, and back.
  cv::Point2d ToPlane(const LatLon& position) const;
  LatLon FromPlane(const cv::Point2d& east_north) const;

 private:
  bool initialized_ = false;
  LocalEnu plane_;
  cv::Vec2d x_;
  cv::Matx22d P_;
};

// Per-axis standard deviation of an isotropic 2-D Gaussian whose 68% radius is `sigma_m`, and
// back.
double AxisSigma(double sigma_m);
double RadialSigma(double axis_sigma);

}  // namespace glvl
