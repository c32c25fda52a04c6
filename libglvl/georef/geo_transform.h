// GeoTransform: the affine map between raster pixels and a CRS, and glvl's pixel convention.
//
// PIXEL CONVENTION (the one place it is defined):
//   Everywhere in glvl (keypoints, homographies, GeoMap, patches) a pixel coordinate uses
//   OpenCV's convention: (0, 0) is the CENTRE of the top-left pixel, x to the right, y down;
//   pixel (i, j) covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5].
//   GDAL's geotransform uses (0, 0) for the top-left CORNER of the top-left pixel. The two
//   differ by half a pixel, and GeoTransform::Apply() / Inverse() convert between them: it is
//   the only code that adds or subtracts that 0.5.
//
//   GDAL:   x_crs = gt[0] + (col + 0.5) * gt[1] + (row + 0.5) * gt[2]   for OpenCV pixel (col, row)
//           y_crs = gt[3] + (col + 0.5) * gt[4] + (row + 0.5) * gt[5]
#pragma once

#include <array>
#include <opencv2/core/types.hpp>

namespace glvl {

class GeoTransform {
 public:
  // The identity (one CRS unit per pixel); use FromGdal() or NorthUp().
  GeoTransform();

  // From GDAL's six coefficients (GDALDataset::GetGeoTransform()). Throws std::invalid_argument
  // when the transform is not invertible.
  static GeoTransform FromGdal(const std::array<double, 6>& coefficients);

  // A north-up transform whose raster of `width` x `height` pixels spans the CRS rectangle with
  // top-left corner (left, top) and bottom-right corner (right, bottom); these are pixel corners.
  static GeoTransform NorthUp(double left, double top, double right, double bottom, int width,
                              int height);

  // CRS coordinates of an OpenCV-convention pixel position.
  cv::Point2d Apply(const cv::Point2d& pixel) const;
  // The OpenCV-convention pixel position of CRS coordinates.
  cv::Point2d Inverse(const cv::Point2d& crs) const;

  const std::array<double, 6>& gdal() const { return forward_; }

 private:
  std::array<double, 6> forward_;
  std::array<double, 6> inverse_;
};

}  // namespace glvl
