#include "libglvl/simulation/image_effects.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libglvl/simulation/seeding.h"
#include "libglvl/util/check.h"

namespace glvl {
namespace {

constexpr float kDisplayGamma = 2.2f;

// An independent generator for one effect, drawn from the frame's generator, so that turning one
// effect on or off does not change the random numbers of the others.
cv::RNG Split(cv::RNG& rng) {
  const std::uint64_t high = rng.next(), low = rng.next();
  const std::uint64_t state = simulation_internal::SplitMix64((high << 32) | low);
  return cv::RNG(state == 0 ? 1 : state);
}

// x u with u uniform in [-1, 1) or [0, 1): always one draw, so later draws do not depend on x.
double Symmetric(cv::RNG& rng, double x) { return x * rng.uniform(-1.0, 1.0); }
double UpTo(cv::RNG& rng, double x) { return x * rng.uniform(0.0, 1.0); }

bool AllOff(const ImagingOptions& o) {
  return (o.shadows == 0 || o.shadow_strength == 0) && o.haze == 0 && o.defocus_sigma_px == 0 &&
         o.motion_blur_px == 0 && o.exposure_ev == 0 && o.vignetting == 0 && o.white_balance == 0 &&
         o.noise_sigma == 0 && o.shot_noise == 0 && o.gamma == 1 && o.gamma_jitter == 0 &&
         o.saturation == 1 && o.saturation_jitter == 0;
}

// Multiplies `linear` by (1 - shadow), where shadow is a few soft dark blobs.
void AddShadows(cv::Mat* linear, const ImagingOptions& o, cv::RNG rng) {
  const int count = rng.uniform(0, o.shadows + 1);
  if (count == 0) return;
  // Drawn at 1/8 resolution and blurred: cloud shadows are soft and large.
  const cv::Size small(std::max(4, linear->cols / 8), std::max(4, linear->rows / 8));
  const double diagonal = std::hypot(small.width, small.height);
  cv::Mat shadow = cv::Mat::zeros(small, CV_32FC1);
  for (int i = 0; i < count; ++i) {
    cv::Mat blob = cv::Mat::zeros(small, CV_32FC1);
    const cv::Point centre(rng.uniform(-small.width / 4, small.width + small.width / 4),
                           rng.uniform(-small.height / 4, small.height + small.height / 4));
    const cv::Size axes(std::max(1, static_cast<int>(diagonal * rng.uniform(0.1, 0.35))),
                        std::max(1, static_cast<int>(diagonal * rng.uniform(0.05, 0.25))));
    const double strength = rng.uniform(0.3, 1.0) * o.shadow_strength;
    cv::ellipse(blob, centre, axes, rng.uniform(0.0, 180.0), 0, 360, cv::Scalar(strength), -1);
    const double sigma = std::max(1.0, std::min(axes.width, axes.height) * 0.5);
    cv::GaussianBlur(blob, blob, cv::Size(0, 0), sigma);
    cv::max(shadow, blob, shadow);
  }
  cv::Mat full;
  cv::resize(shadow, full, linear->size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat keep = 1.0f - full;
  cv::Mat keep3;
  cv::merge(std::vector<cv::Mat>{keep, keep, keep}, keep3);
  cv::multiply(*linear, keep3, *linear);
}

void AddMotionBlur(cv::Mat* linear, double length, double angle) {
  const int size = 2 * static_cast<int>(std::ceil(length / 2)) + 3;
  cv::Mat kernel = cv::Mat::zeros(size, size, CV_32FC1);
  const double c = (size - 1) / 2.0;
  const int samples = std::max(8, static_cast<int>(length * 8));
  for (int i = 0; i <= samples; ++i) {
    const double t = (static_cast<double>(i) / samples - 0.5) * length;
    const double x = c + t * std::cos(angle), y = c + t * std::sin(angle);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    kernel.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    kernel.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    kernel.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    kernel.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  kernel /= cv::sum(kernel)[0];
  cv::filter2D(*linear, *linear, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
}

// Darkens the corners of a linear-light image: the gain falls from 1 at the centre to
// 1 - amount at the corners (1 - amount r^2 (2 - r^2), r the normalised radius).
void AddVignetting(cv::Mat* linear, double amount) {
  cv::Mat falloff(linear->size(), CV_32FC3);
  const double cx = (linear->cols - 1) / 2.0, cy = (linear->rows - 1) / 2.0;
  const double r2_max = cx * cx + cy * cy;
  for (int y = 0; y < linear->rows; ++y) {
    cv::Vec3f* row = falloff.ptr<cv::Vec3f>(y);
    for (int x = 0; x < linear->cols; ++x) {
      const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2_max;
      const float gain = static_cast<float>(1 - amount * r2 * (2 - r2));
      row[x] = cv::Vec3f(gain, gain, gain);
    }
  }
  cv::multiply(*linear, falloff, *linear);
}

// Read noise (noise_sigma, in 8-bit levels) and shot noise (variance shot_noise per level of
// signal), in linear light.
void AddSensorNoise(cv::Mat* linear, const ImagingOptions& o, cv::RNG& rng) {
  cv::Mat normal(linear->size(), CV_32FC3);
  rng.fill(normal, cv::RNG::NORMAL, 0, 1);
  const float read2 = static_cast<float>(o.noise_sigma * o.noise_sigma);
  const float shot = static_cast<float>(o.shot_noise);
  for (int y = 0; y < linear->rows; ++y) {
    float* value = linear->ptr<float>(y);
    const float* n = normal.ptr<float>(y);
    for (int x = 0; x < linear->cols * 3; ++x) {
      const float levels = std::max(0.0f, value[x]) * 255;
      value[x] += std::sqrt(read2 + shot * levels) * n[x] / 255;
    }
  }
}

// Scales each pixel's colour away from (or towards) its luma by `saturation`.
void Saturate(cv::Mat* image, double saturation) {
  for (int y = 0; y < image->rows; ++y) {
    cv::Vec3f* row = image->ptr<cv::Vec3f>(y);
    for (int x = 0; x < image->cols; ++x) {
      const float luma = 0.114f * row[x][0] + 0.587f * row[x][1] + 0.299f * row[x][2];
      for (int c = 0; c < 3; ++c) {
        row[x][c] = luma + (row[x][c] - luma) * static_cast<float>(saturation);
      }
    }
  }
}

}  // namespace

cv::Mat ApplyImaging(const cv::Mat& image, const ImagingOptions& o, cv::RNG& rng) {
  CV_Assert(image.type() == CV_8UC3);
  ThrowIfInvalid(o);
  if (AllOff(o)) return image.clone();
  // One generator per effect, always drawn in this order.
  cv::RNG shadows_rng = Split(rng), haze_rng = Split(rng), defocus_rng = Split(rng),
          motion_rng = Split(rng), exposure_rng = Split(rng), balance_rng = Split(rng),
          noise_rng = Split(rng), tone_rng = Split(rng);

  cv::Mat linear;
  image.convertTo(linear, CV_32FC3, 1.0 / 255);
  cv::pow(linear, kDisplayGamma, linear);

  // Scene.
  if (o.shadows > 0 && o.shadow_strength > 0) AddShadows(&linear, o, shadows_rng);
  if (o.haze > 0) {
    const double amount = UpTo(haze_rng, o.haze);
    // A pale, slightly blue sky light (BGR), in linear light.
    const cv::Scalar sky(std::pow(0.90, 2.2), std::pow(0.87, 2.2), std::pow(0.84, 2.2));
    linear = linear * (1 - amount) + sky * amount;
  }

  // Lens.
  if (o.defocus_sigma_px > 0) {
    const double sigma = UpTo(defocus_rng, o.defocus_sigma_px);
    if (sigma > 0.05) cv::GaussianBlur(linear, linear, cv::Size(0, 0), sigma);
  }
  if (o.motion_blur_px > 0) {
    const double length = UpTo(motion_rng, o.motion_blur_px);
    const double angle = motion_rng.uniform(0.0, CV_PI);
    if (length > 0.5) AddMotionBlur(&linear, length, angle);
  }
  if (o.vignetting > 0) AddVignetting(&linear, o.vignetting);

  // Sensor.
  const double exposure = std::pow(2.0, Symmetric(exposure_rng, o.exposure_ev));
  const double red = 1 + Symmetric(balance_rng, o.white_balance);
  const double blue = 1 + Symmetric(balance_rng, o.white_balance);
  if (exposure != 1 || red != 1 || blue != 1) {
    cv::multiply(linear, cv::Scalar(exposure * blue, exposure, exposure * red), linear);
  }
  if (o.noise_sigma > 0 || o.shot_noise > 0) AddSensorNoise(&linear, o, noise_rng);
  cv::max(linear, 0.0, linear);
  cv::min(linear, 1.0, linear);

  // Output: tone curve and saturation.
  const double gamma = o.gamma + Symmetric(tone_rng, o.gamma_jitter);
  const double saturation = o.saturation + Symmetric(tone_rng, o.saturation_jitter);
  cv::pow(linear, 1.0 / (kDisplayGamma * gamma), linear);
  if (saturation != 1) Saturate(&linear, saturation);
  cv::Mat out;
  linear.convertTo(out, CV_8UC3, 255.0);
  return out;
}

std::vector<uchar> EncodeJpeg(const cv::Mat& image, int quality) {
  GLVL_CHECK_ARG(quality >= 1 && quality <= 100, "JPEG quality " << quality << ", must be 1..100");
  std::vector<uchar> bytes;
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY,     quality,
                                   cv::IMWRITE_JPEG_OPTIMIZE,    0,
                                   cv::IMWRITE_JPEG_PROGRESSIVE, 0};
  GLVL_CHECK_IO(cv::imencode(".jpg", image, bytes, params), "cannot encode a frame as JPEG");
  return bytes;
}

}  // namespace glvl
