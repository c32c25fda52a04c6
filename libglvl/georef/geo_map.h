// GeoMap: a geo-referenced raster map, read through GDAL.
//
// A GeoMap opens any of the forms maps come in:
//  1. any GDAL raster with a geotransform and a CRS: a GeoTIFF in a projected or geographic CRS,
//     an image with a world file (.pgw, .jgw, .wld; the CRS from a .prj or GeoMapOptions::crs),
//     a VRT;
//  2. a tile set: a CSV listing tile images with their top-left and bottom-right corner latitude
//     and longitude (the layout of TIERS/wildnav's map.csv: quoted names, spaces after commas).
//     The tiles become one GDAL VRT mosaic in EPSG:4326 at the finest tile resolution (tiles
//     of slightly different sizes are resampled bilinearly); tiles listed but absent are holes,
//     reported by missing_tiles();
//  3. one image with its lower-left and upper-right corner latitude and longitude.
// Pixels read outside the map or in holes come back with mask 0. Reads are windowed (GDAL
// RasterIO, with overviews when the raster has them), so the size of the map does not bound
// memory: a 50,000 x 50,000 px map is read one patch at a time.
//
// Pixel coordinates follow glvl's convention, defined in geo_transform.h: (0, 0) is the centre of
// the top-left pixel. A GeoMap is cheap to copy: copies share the open dataset, and reads from
// several threads are serialised.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/georef/crs.h"
#include "libglvl/georef/geo_transform.h"
#include "libglvl/georef/geodesy.h"

namespace glvl {

struct GeoMapOptions {
  // CRS of the raster when the file has none (an image with a world file but no .prj), or to
  // override it: anything OGR reads ("EPSG:32615", WKT, PROJ). Empty: use the file's CRS.
  std::string crs;
};

// A window of the map read into memory.
struct MapPatch {
  // CV_8UC3 (BGR) for colour maps, CV_8UC1 for one-band maps.
  cv::Mat image;
  // CV_8UC1: 255 where the map has data, 0 outside the map, in holes and where alpha is 0.
  cv::Mat mask;

  // The image as 8-bit gray (itself when it has one channel).
  cv::Mat Gray() const;
};

// A bounding box in WGS 84 degrees.
struct GeoBounds {
  double min_lat = 0, min_lon = 0, max_lat = 0, max_lon = 0;
  bool Contains(const LatLon& position) const {
    return position.lat >= min_lat && position.lat <= max_lat && position.lon >= min_lon &&
           position.lon <= max_lon;
  }
};

// One image of a tile set, with the WGS 84 corners of its outer pixel edges.
struct MapTile {
  std::string path;
  LatLon top_left;
  LatLon bottom_right;
};

class GeoMap {
 public:
  // Opens a GDAL raster, or a tile-set CSV when `path` ends in ".csv". Throws std::runtime_error
  // when the file is missing or unreadable, std::invalid_argument when it is not geo-referenced
  // or the CSV is malformed; the message names the file and the fault.
  static GeoMap Open(const std::string& path, const GeoMapOptions& options = {});

  // Opens a tile set described by a CSV with columns Filename, Top_left_lat, Top_left_lon,
  // Bottom_right_lat, Bottom_right_lon (or _long); tile paths are relative to the CSV.
  static GeoMap FromTileCsv(const std::string& csv_path);

  // Mosaics north-up tiles into one map in EPSG:4326; `label` names it in messages and path().
  // Tiles whose file does not exist are holes, listed by missing_tiles(); a tile that exists but
  // cannot be read is an error, and so is a mosaic with more than 256 times the pixels of its
  // tiles (a corner typed wrong, tiles far apart or of very different resolutions).
  static GeoMap FromTiles(const std::string& label, const std::vector<MapTile>& tiles);

  // Opens one image (PNG, JPEG, TIFF, ...) spanning the given corners.
  static GeoMap FromCorners(const std::string& image_path, const LatLon& lower_left,
                            const LatLon& upper_right);

  // The path it was opened from.
  const std::string& path() const;
  int width() const;
  int height() const;
  // Channels of the patches Read() returns: 3 (BGR) or 1 (gray).
  int channels() const;

  const CrsTransform& crs() const;
  const GeoTransform& geo_transform() const;

  // Ground size of one pixel in metres along x and y, measured geodesically at the map centre.
  cv::Point2d ground_resolution() const;
  // Geometric mean of the two: the map's metres per pixel.
  double meters_per_pixel() const;
  // The WGS 84 bounding box of the whole raster (its edges, densified).
  GeoBounds extent() const;

  // For tile sets: the number of tiles listed, and the paths of those not found (holes).
  // 0 and empty for a single raster.
  int tile_count() const;
  const std::vector<std::string>& missing_tiles() const;

  LatLon PixelToWgs84(const cv::Point2d& pixel) const;
  cv::Point2d Wgs84ToPixel(const LatLon& position) const;
  // True when `pixel` lies on the raster (it may still be a hole: see Read()'s mask).
  bool Contains(const cv::Point2d& pixel) const;

  // Reads the pixels of `window` (integer pixel rows and columns; it may reach past the map),
  // resampled to `size` (area averaging when shrinking, bicubic when enlarging). Output pixel
  // (u, v) is centred on map pixel (window.x + (u + 0.5) * sx - 0.5, ...), sx = window.width /
  // size.width. Throws std::invalid_argument for an empty window or size, std::runtime_error when
  // GDAL fails to read.
  MapPatch Read(const cv::Rect& window, const cv::Size& size) const;
  MapPatch Read(const cv::Rect& window) const { return Read(window, window.size()); }
  // False when GDAL knows, without reading a pixel, that `window` holds no data (off the map,
  // or only blocks of a sparse GeoTIFF that were never written: GDALGetDataCoverageStatus);
  // true otherwise, also when the format cannot tell. What the index build uses to skip the empty
  // parts of a huge, mostly empty map cheaply.
  bool MayHaveData(const cv::Rect& window) const;

 private:
  struct Impl;
  explicit GeoMap(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

}  // namespace glvl
