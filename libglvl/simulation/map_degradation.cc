#include "libglvl/simulation/map_degradation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "libglvl/georef/raster_writer.h"
#include "libglvl/util/check.h"

namespace glvl {
namespace {

constexpr double kMaxMegapixels = 40;

// Gaussian blur that ignores no-data pixels (normalised convolution).
void BlurValid(cv::Mat* image, const cv::Mat& mask, double sigma) {
  cv::Mat weight, values;
  mask.convertTo(weight, CV_32F, 1.0 / 255);
  image->convertTo(values, CV_32F);
  std::vector<cv::Mat> planes;
  cv::split(values, planes);
  cv::Mat blurred_weight;
  cv::GaussianBlur(weight, blurred_weight, cv::Size(0, 0), sigma);
  cv::max(blurred_weight, 1e-6, blurred_weight);
  for (cv::Mat& plane : planes) {
    cv::multiply(plane, weight, plane);
    cv::GaussianBlur(plane, plane, cv::Size(0, 0), sigma);
    cv::divide(plane, blurred_weight, plane);
  }
  cv::merge(planes, values);
  values.convertTo(*image, image->type());
  image->setTo(0, mask == 0);
}

void ColourGrade(cv::Mat* image, const cv::Mat& mask, const MapDegradationOptions& o) {
  const int channels = image->channels();
  const double gains[3] = {o.blue_gain, 1.0, o.red_gain};
  for (int y = 0; y < image->rows; ++y) {
    uchar* row = image->ptr<uchar>(y);
    const uchar* valid = mask.ptr<uchar>(y);
    for (int x = 0; x < image->cols; ++x) {
      if (!valid[x]) continue;
      double value[3];
      for (int c = 0; c < channels; ++c) {
        const double gain = channels == 3 ? gains[c] : 1.0;
        const double v = (row[x * channels + c] * o.contrast + o.brightness) * gain / 255;
        value[c] = std::pow(std::clamp(v, 0.0, 1.0), 1 / o.gamma) * 255;
      }
      if (channels == 3 && o.saturation != 1) {
        const double luma = 0.114 * value[0] + 0.587 * value[1] + 0.299 * value[2];
        for (double& v : value) v = luma + (v - luma) * o.saturation;
      }
      for (int c = 0; c < channels; ++c) row[x * channels + c] = cv::saturate_cast<uchar>(value[c]);
    }
  }
}

}  // namespace

DegradedMap DegradeMap(const GeoMap& map, const MapDegradationOptions& options) {
  ThrowIfInvalid(options);
  const double source_m = map.meters_per_pixel();
  const double factor = options.resolution_m > 0 ? options.resolution_m / source_m : 1.0;
  GLVL_CHECK_ARG(factor >= 1 - 1e-6, "MapDegradationOptions.resolution_m = "
                                         << options.resolution_m << " m/px is finer than the map '"
                                         << map.path() << "' (" << source_m
                                         << " m/px): a degraded map can only be coarser");
  const int width = std::max(1, static_cast<int>(std::lround(map.width() / factor)));
  const int height = std::max(1, static_cast<int>(std::lround(map.height() / factor)));
  GLVL_CHECK_ARG(static_cast<double>(width) * height <= kMaxMegapixels * 1e6,
                 "degraded map of '" << map.path() << "' would be " << width << " x " << height
                                     << " px, more than " << kMaxMegapixels
                                     << " megapixels; choose a coarser resolution_m");
  MapPatch patch = map.Read(cv::Rect(0, 0, map.width(), map.height()), cv::Size(width, height));
  DegradedMap result;
  result.image = patch.image;
  result.mask = patch.mask;
  std::array<double, 6> gt = map.geo_transform().gdal();
  const double column = static_cast<double>(map.width()) / width;
  const double row = static_cast<double>(map.height()) / height;
  gt[1] *= column;
  gt[4] *= column;
  gt[2] *= row;
  gt[5] *= row;
  result.transform = GeoTransform::FromGdal(gt);
  result.crs = map.crs().Wkt();
  if (options.blur_sigma_px > 0) BlurValid(&result.image, result.mask, options.blur_sigma_px);
  if (options.brightness != 0 || options.contrast != 1 || options.gamma != 1 ||
      options.saturation != 1 || options.red_gain != 1 || options.blue_gain != 1) {
    ColourGrade(&result.image, result.mask, options);
  }
  return result;
}

void WriteDegradedMap(const GeoMap& map, const MapDegradationOptions& options,
                      const std::string& path) {
  const DegradedMap degraded = DegradeMap(map, options);
  const bool has_holes =
      static_cast<std::size_t>(cv::countNonZero(degraded.mask)) < degraded.mask.total();
  WriteGeoTiff(path, degraded.image, degraded.transform, degraded.crs,
               has_holes ? degraded.mask : cv::Mat());
}

}  // namespace glvl
