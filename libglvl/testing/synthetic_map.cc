#include "libglvl/testing/synthetic_map.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "libglvl/georef/raster_writer.h"
#include "libglvl/testing/detector_conformance.h"
#include "libglvl/util/check.h"

namespace glvl {

GeoMap WriteSyntheticMap(const std::string& path, cv::Size size, double meters_per_pixel,
                         std::uint64_t seed) {
  std::vector<cv::Mat> channels;
  for (std::uint64_t c = 0; c < 3; ++c) channels.push_back(MakeShapesImage(size, seed * 3 + c));
  cv::Mat image;
  cv::merge(channels, image);
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  const double left = 300000, top = 6700000;
  WriteGeoTiff(path, image,
               GeoTransform::NorthUp(left, top, left + size.width * meters_per_pixel,
                                     top - size.height * meters_per_pixel, size.width, size.height),
               "EPSG:32635");
  return GeoMap::Open(path);
}

cv::Matx33d NadirMapFromFrame(cv::Size frame_size, cv::Point2d centre,
                              double map_pixels_per_frame_pixel, double heading_deg,
                              double perspective) {
  const double t = heading_deg * CV_PI / 180.0, s = map_pixels_per_frame_pixel;
  const cv::Point2d c((frame_size.width - 1) / 2.0, (frame_size.height - 1) / 2.0);
  // Frame centred at the origin, with a projective term, then rotated clockwise (y down) by t,
  // scaled and moved onto `centre`.
  const cv::Matx33d to_origin(1, 0, -c.x, 0, 1, -c.y, 0, 0, 1);
  const cv::Matx33d tilt(1, 0, 0, 0, 1, 0, 0, perspective, 1);
  const cv::Matx33d rotate(s * std::cos(t), -s * std::sin(t), 0, s * std::sin(t), s * std::cos(t),
                           0, 0, 0, 1);
  const cv::Matx33d move(1, 0, centre.x, 0, 1, centre.y, 0, 0, 1);
  return move * rotate * tilt * to_origin;
}

GeoMap WriteSparseMap(const std::string& path, cv::Size size, const cv::Rect& block) {
  GDALAllRegister();
  char** options = CSLSetNameValue(nullptr, "TILED", "YES");
  options = CSLSetNameValue(options, "SPARSE_OK", "TRUE");
  GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
      path.c_str(), size.width, size.height, 1, GDT_Byte, options);
  CSLDestroy(options);
  GLVL_CHECK_IO(ds != nullptr, "cannot create '" << path << "'");
  double transform[6] = {300000, 0.5, 0, 6700000, 0, -0.5};
  ds->SetGeoTransform(transform);
  OGRSpatialReference utm;
  utm.importFromEPSG(32635);
  ds->SetSpatialRef(&utm);
  cv::Mat pixels(block.size(), CV_8UC1);
  cv::randu(pixels, 1, 255);
  const CPLErr status = ds->GetRasterBand(1)->RasterIO(
      GF_Write, block.x, block.y, block.width, block.height, pixels.data, block.width,
      block.height, GDT_Byte, 0, 0, nullptr);
  GDALClose(ds);
  GLVL_CHECK_IO(status == CE_None, "cannot write '" << path << "'");
  return GeoMap::Open(path);
}

cv::Mat RenderView(const GeoMap& map, const cv::Matx33d& map_from_frame, cv::Size frame_size) {
  const MapPatch whole = map.Read({0, 0, map.width(), map.height()});
  cv::Mat view;
  cv::warpPerspective(whole.image, view, cv::Mat(map_from_frame), frame_size,
                      cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT);
  return view;
}

GeoMap WriteTileSetWithHole(const std::string& dir) {
  const GeoMap source = WriteSyntheticMap(dir + "/a.tif", {400, 400}, 0.5, 3);
  GLVL_CHECK(cv::imwrite(dir + "/a.png", source.Read({0, 0, 400, 400}).image));
  std::ofstream(dir + "/tiles.csv")
      << "Filename,Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_lon\n"
         "a.png,60.4020,22.4600,60.4002,22.4636\n"
         "b.png,60.4020,22.4636,60.4002,22.4672\n";
  return GeoMap::Open(dir + "/tiles.csv");
}

}  // namespace glvl
