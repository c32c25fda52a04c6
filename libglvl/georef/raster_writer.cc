#include "libglvl/georef/raster_writer.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <vector>

#include "libglvl/util/check.h"

namespace glvl {

void WriteGeoTiff(const std::string& path, const cv::Mat& image, const GeoTransform& transform,
                  const std::string& crs, const cv::Mat& mask) {
  GLVL_CHECK_ARG(!image.empty() && (image.type() == CV_8UC1 || image.type() == CV_8UC3),
                 "WriteGeoTiff('" << path << "'): expected a CV_8UC1 or CV_8UC3 image");
  GLVL_CHECK_ARG(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == image.size()),
                 "WriteGeoTiff('" << path << "'): mask must be CV_8UC1 of the image's size");
  GDALAllRegister();
  OGRSpatialReference srs;
  GLVL_CHECK_ARG(srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE, "unknown CRS '" << crs << "'");
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  GLVL_CHECK(driver != nullptr);
  const int colour_bands = image.channels() == 3 ? 3 : 1;
  const int bands = colour_bands + (mask.empty() ? 0 : 1);
  char** options = nullptr;
  options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
  options = CSLSetNameValue(options, "TILED", "YES");
  options = CSLSetNameValue(options, "BIGTIFF", "IF_SAFER");  // a region's mosaic passes 4 GB
  if (colour_bands == 3) options = CSLSetNameValue(options, "PHOTOMETRIC", "RGB");
  if (!mask.empty()) options = CSLSetNameValue(options, "ALPHA", "YES");
  CPLPushErrorHandler(CPLQuietErrorHandler);
  GDALDataset* dataset =
      driver->Create(path.c_str(), image.cols, image.rows, bands, GDT_Byte, options);
  CPLPopErrorHandler();
  CSLDestroy(options);
  GLVL_CHECK_IO(dataset != nullptr, "cannot create GeoTIFF '" << path << "'");
  std::array<double, 6> gt = transform.gdal();
  dataset->SetGeoTransform(gt.data());
  dataset->SetSpatialRef(&srs);
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  if (colour_bands == 3) std::swap(planes[0], planes[2]);  // BGR -> RGB
  if (!mask.empty()) planes.push_back(mask);
  CPLErr status = CE_None;
  for (int b = 0; b < bands && status == CE_None; ++b) {
    cv::Mat plane = planes[b].isContinuous() ? planes[b] : planes[b].clone();
    status =
        dataset->GetRasterBand(b + 1)->RasterIO(GF_Write, 0, 0, image.cols, image.rows, plane.data,
                                                image.cols, image.rows, GDT_Byte, 0, 0, nullptr);
  }
  GDALClose(dataset);
  GLVL_CHECK_IO(status == CE_None, "error writing GeoTIFF '" << path << "'");
}

}  // namespace glvl
