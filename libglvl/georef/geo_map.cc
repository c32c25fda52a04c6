#include "libglvl/georef/geo_map.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_vsi.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"
#include "libglvl/util/strings.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

void RegisterGdalDrivers() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// Silences GDAL's default stderr error printer for its lifetime (the library never prints) and
// keeps the last message for our exceptions.
class GdalErrorScope {
 public:
  GdalErrorScope() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~GdalErrorScope() { CPLPopErrorHandler(); }
  static std::string LastMessage() {
    const char* message = CPLGetLastErrorMsg();
    return message && *message ? std::string(": ") + message : std::string();
  }
};

using DatasetPtr = GDALDatasetUniquePtr;  // closes with GDALClose()

// A unique /vsimem/ folder for the VRT files of one GeoMap; removed with it.
std::string NewMemoryFolder() {
  static std::atomic<long> counter{0};
  return "/vsimem/glvl_map_" + std::to_string(counter++);
}

std::string Wgs84Wkt() {
  OGRSpatialReference wgs84;
  wgs84.importFromEPSG(4326);
  char* wkt = nullptr;
  wgs84.exportToWkt(&wkt);
  std::string text = wkt;
  CPLFree(wkt);
  return text;
}

void CheckCorners(const LatLon& top_left, const LatLon& bottom_right, const std::string& where) {
  const auto valid = [](const LatLon& p) {
    return std::abs(p.lat) <= 90 && std::abs(p.lon) <= 180;
  };
  GLVL_CHECK_ARG(valid(top_left) && valid(bottom_right),
                 where << ": corner outside WGS 84 range (top-left " << top_left
                       << ", bottom-right " << bottom_right << ")");
  GLVL_CHECK_ARG(top_left.lat > bottom_right.lat && bottom_right.lon > top_left.lon,
                 where << ": top-left corner " << top_left << " must be north-west of bottom-right "
                       << bottom_right);
}

// The text of `path`'s ".prj" sidecar (an ESRI WKT CRS), or "" when there is none.
std::string ReadPrjSidecar(const std::string& path) {
  for (const char* extension : {"prj", "PRJ"}) {
    const std::string prj = CPLResetExtension(path.c_str(), extension);
    std::ifstream file(prj);
    if (!file) continue;
    std::stringstream text;
    text << file.rdbuf();
    return Trim(text.str());
  }
  return "";
}

}  // namespace

struct GeoMap::Impl {
  std::string path;
  DatasetPtr dataset;
  std::vector<int> bands;  // GDAL band numbers read into B, G, R (or the one gray band)
  GeoTransform geo_transform;
  std::unique_ptr<CrsTransform> crs;
  std::vector<std::pair<double, double>> band_range;  // for non-8-bit data: min, max per band
  int tile_count = 0;
  std::vector<std::string> missing_tiles;
  std::string memory_folder;  // /vsimem/ files to delete, for tile sets
  // A tile set opens instantly as a VRT mosaic over the tile images, but every window read from
  // it resamples the tiles onto the mosaic grid again (a 150 m patch of the turku tiles cost
  // 60 ms, 7 s for all of them). So the first Read() copies the mosaic once into a temporary
  // tiled GeoTIFF (4 s for turku), deleted with the map, and reads from that: memory stays
  // bounded and later windows cost about 10 ms.
  bool cache_on_read = false;
  std::string cache_path;
  mutable std::mutex mutex;  // GDAL datasets are not thread-safe

  ~Impl() {
    dataset.reset();
    if (!memory_folder.empty()) VSIRmdirRecursive(memory_folder.c_str());
    if (!cache_path.empty()) VSIUnlink(cache_path.c_str());
  }

  // Replaces the mosaic VRT by a GeoTIFF copy of it; called with `mutex` held. When the copy
  // cannot be written (a full or read-only temporary folder) the map goes on reading the VRT.
  void CacheMosaic() {
    cache_on_read = false;
    static std::atomic<long> counter{0};
    const std::string copy_path =
        (fs::temp_directory_path() /
         ("glvl_mosaic_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".tif"))
            .string();
    // SPARSE_OK: the blocks of holes and of the mosaic's empty corners are not written (they
    // read back as alpha 0, and GeoMap::MayHaveData knows them empty).
    const char* argv[] = {"-of", "GTiff", "-co", "TILED=YES", "-co", "COMPRESS=DEFLATE",
                          "-co", "ZLEVEL=1", "-co", "PREDICTOR=2", "-co", "BIGTIFF=IF_SAFER",
                          "-co", "SPARSE_OK=TRUE", nullptr};
    GDALTranslateOptions* options = GDALTranslateOptionsNew(const_cast<char**>(argv), nullptr);
    GdalErrorScope errors;
    int usage_error = 0;
    GDALDatasetH copy = GDALTranslate(copy_path.c_str(), GDALDataset::ToHandle(dataset.get()),
                                      options, &usage_error);
    GDALTranslateOptionsFree(options);
    if (copy == nullptr) {
      VSIUnlink(copy_path.c_str());
      return;
    }
    cache_path = copy_path;
    dataset.reset(GDALDataset::FromHandle(copy));
  }

  // Sets up everything from an open dataset; `crs_override` replaces the file's CRS.
  void Init(const std::string& crs_override) {
    GDALDataset& ds = *dataset;
    GLVL_CHECK_ARG(ds.GetRasterCount() > 0, "map '" << path << "' has no raster bands");
    std::array<double, 6> gt;
    GLVL_CHECK_ARG(ds.GetGeoTransform(gt.data()) == CE_None,
                   "map '" << path << "' has no georeference (no geotransform"
                           << (ds.GetGCPCount() > 0 ? "; it has GCPs only: warp it first with "
                                                      "gdalwarp"
                                                    : "; add a world file or use a GeoTIFF")
                           << ")");
    geo_transform = GeoTransform::FromGdal(gt);
    std::string definition = crs_override;
    const OGRSpatialReference* srs = ds.GetSpatialRef();
    if (definition.empty() && (srs == nullptr || srs->IsEmpty())) {
      // GDAL reads world files but not the ESRI .prj that usually comes with them.
      definition = ReadPrjSidecar(path);
    }
    if (definition.empty()) {
      GLVL_CHECK_ARG(srs != nullptr && !srs->IsEmpty(),
                     "map '" << path
                             << "' has a geotransform but no CRS; add a .prj file beside it "
                             << "or give the CRS (GeoMapOptions::crs, --map-crs EPSG:XXXX)");
      char* wkt = nullptr;
      const char* options[] = {"FORMAT=WKT2_2018", nullptr};
      srs->exportToWkt(&wkt, options);
      definition = wkt;
      CPLFree(wkt);
    }
    crs = std::make_unique<CrsTransform>(definition);

    // Colour bands: R, G, B by colour interpretation when the file says so, else the first three.
    const int count = ds.GetRasterCount();
    int red = 0, green = 0, blue = 0, gray = 0;
    for (int b = 1; b <= count; ++b) {
      switch (ds.GetRasterBand(b)->GetColorInterpretation()) {
        case GCI_RedBand:
          red = red ? red : b;
          break;
        case GCI_GreenBand:
          green = green ? green : b;
          break;
        case GCI_BlueBand:
          blue = blue ? blue : b;
          break;
        case GCI_GrayIndex:
          gray = gray ? gray : b;
          break;
        default:
          break;
      }
    }
    GLVL_CHECK_ARG(ds.GetRasterBand(1)->GetColorTable() == nullptr,
                   "map '" << path << "' is a paletted image; expand it first "
                           << "(gdal_translate -expand rgb)");
    if (red && green && blue) {
      bands = {blue, green, red};
    } else if (count >= 3 && !gray) {
      bands = {3, 2, 1};
    } else {
      bands = {gray ? gray : 1};
    }
    for (int b : bands) {
      GDALRasterBand* band = ds.GetRasterBand(b);
      if (band->GetRasterDataType() == GDT_Byte) {
        band_range.push_back({0.0, 255.0});
        continue;
      }
      // Wider data (16-bit, float) is stretched linearly from its min and max to 0..255.
      double min = 0, max = 0, mean = 0, stddev = 0;
      GdalErrorScope errors;
      GLVL_CHECK_IO(band->GetStatistics(TRUE, TRUE, &min, &max, &mean, &stddev) == CE_None,
                    "map '" << path << "': cannot compute statistics of band " << b
                            << GdalErrorScope::LastMessage());
      band_range.push_back({min, max > min ? max : min + 1});
    }
  }
};

GeoMap::GeoMap(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

GeoMap GeoMap::Open(const std::string& path, const GeoMapOptions& options) {
  if (EndsWithNoCase(path, ".csv")) {
    GLVL_CHECK_ARG(options.crs.empty(), "map '" << path << "': a tile set is always in WGS 84; "
                                                << "do not give a CRS");
    return FromTileCsv(path);
  }
  GLVL_CHECK_IO(fs::exists(path), "map '" << path << "': no such file");
  RegisterGdalDrivers();
  auto impl = std::make_shared<Impl>();
  impl->path = path;
  {
    GdalErrorScope errors;
    impl->dataset.reset(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    GLVL_CHECK_IO(impl->dataset != nullptr,
                  "map '" << path << "': not a readable raster" << GdalErrorScope::LastMessage());
  }
  impl->Init(options.crs);
  return GeoMap(std::move(impl));
}

namespace {

// Builds the VRT mosaic of `tiles` (those that exist) in `folder`; returns the open mosaic.
// The mosaic spans `extent` (all listed tiles, holes included).
// `tile_pixels` receives the pixel count of the tiles, summed.
DatasetPtr BuildMosaic(const std::vector<MapTile>& tiles, const GeoBounds& extent,
                       const std::string& folder, const std::string& label, double* tile_pixels) {
  *tile_pixels = 0;
  GDALDriver* vrt_driver = GetGDALDriverManager()->GetDriverByName("VRT");
  GLVL_CHECK(vrt_driver != nullptr);
  const std::string wgs84 = Wgs84Wkt();
  std::vector<std::string> names;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const MapTile& tile = tiles[i];
    GdalErrorScope errors;
    DatasetPtr source(GDALDataset::Open(tile.path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    GLVL_CHECK_IO(source != nullptr, label << ": tile '" << tile.path << "' is not a readable image"
                                           << GdalErrorScope::LastMessage());
    const std::string name = folder + "/tile_" + std::to_string(i) + ".vrt";
    DatasetPtr copy(
        vrt_driver->CreateCopy(name.c_str(), source.get(), FALSE, nullptr, nullptr, nullptr));
    GLVL_CHECK_IO(copy != nullptr, label << ": cannot wrap tile '" << tile.path << "'"
                                         << GdalErrorScope::LastMessage());
    GeoTransform transform = GeoTransform::NorthUp(tile.top_left.lon, tile.top_left.lat,
                                                   tile.bottom_right.lon, tile.bottom_right.lat,
                                                   copy->GetRasterXSize(), copy->GetRasterYSize());
    *tile_pixels += static_cast<double>(copy->GetRasterXSize()) * copy->GetRasterYSize();
    std::array<double, 6> gt = transform.gdal();
    copy->SetGeoTransform(gt.data());
    copy->SetProjection(wgs84.c_str());
    copy.reset();  // flushes the VRT to /vsimem/
    names.push_back(name);
  }
  std::vector<const char*> name_ptrs;
  for (const std::string& name : names) name_ptrs.push_back(name.c_str());
  const auto text = [](double value) { return GLVL_MESSAGE(std::setprecision(17) << value); };
  const std::vector<std::string> args = {"-resolution",        "highest",
                                         "-addalpha",          "-r",
                                         "bilinear",           "-te",
                                         text(extent.min_lon), text(extent.min_lat),
                                         text(extent.max_lon), text(extent.max_lat)};
  std::vector<char*> argv;
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  GDALBuildVRTOptions* options = GDALBuildVRTOptionsNew(argv.data(), nullptr);
  GdalErrorScope errors;
  int usage_error = 0;
  const std::string mosaic_name = folder + "/mosaic.vrt";
  GDALDatasetH mosaic = GDALBuildVRT(mosaic_name.c_str(), static_cast<int>(name_ptrs.size()),
                                     nullptr, name_ptrs.data(), options, &usage_error);
  GDALBuildVRTOptionsFree(options);
  GLVL_CHECK_IO(mosaic != nullptr,
                label << ": cannot mosaic the tiles" << GdalErrorScope::LastMessage());
  return DatasetPtr(GDALDataset::FromHandle(mosaic));
}

}  // namespace

GeoMap GeoMap::FromTileCsv(const std::string& csv_path) {
  GLVL_CHECK_IO(fs::exists(csv_path), "tile list '" << csv_path << "': no such file");
  const CsvTable table = CsvTable::Read(csv_path);
  const int name = table.Column({"Filename", "file", "filename", "tile", "name"});
  const int tl_lat = table.Column({"Top_left_lat", "top_left_latitude", "lt_lat", "LT_lat_map"});
  const int tl_lon = table.Column({"Top_left_lon", "Top_left_long", "lt_lon", "LT_lon_map"});
  const int br_lat =
      table.Column({"Bottom_right_lat", "bottom_right_latitude", "rb_lat", "RB_lat_map"});
  const int br_lon =
      table.Column({"Bottom_right_lon", "Bottom_right_long", "rb_lon", "RB_lon_map"});
  GLVL_CHECK_ARG(table.rows() > 0, csv_path << ": lists no tiles");
  const fs::path folder = fs::path(csv_path).parent_path();
  std::vector<MapTile> tiles;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const std::string where = GLVL_MESSAGE(csv_path << ":" << table.Line(row));
    const std::string& file = table.Text(row, name);
    GLVL_CHECK_ARG(!file.empty(), where << ": empty tile file name");
    MapTile tile{(folder / file).string(),
                 {table.Number(row, tl_lat), table.Number(row, tl_lon)},
                 {table.Number(row, br_lat), table.Number(row, br_lon)}};
    CheckCorners(tile.top_left, tile.bottom_right, where);
    tiles.push_back(std::move(tile));
  }
  return FromTiles(csv_path, tiles);
}

// A mosaic is at the finest tile resolution over the box of every listed tile, so one tile
// whose corners are wrong (a latitude of 04.60 for 60.40), or far from the others, or much coarser
// than them, makes it far larger than the tiles themselves; its copy on the first read would then
// take minutes and gigabytes for nothing. Refused when it has more than kMaxMosaicPerTilePixel
// pixels per pixel of the listed tiles (`tile_pixels`; an absent tile counted as the mean
// present one), naming the tile that spans the most.
void CheckMosaicSize(GDALDataset& mosaic, const std::vector<MapTile>& tiles, double tile_pixels,
                     const std::string& label) {
  constexpr double kMaxMosaicPerTilePixel = 256;
  const double mosaic_pixels =
      static_cast<double>(mosaic.GetRasterXSize()) * mosaic.GetRasterYSize();
  if (mosaic_pixels <= kMaxMosaicPerTilePixel * tile_pixels) return;
  const auto span = [](const MapTile& tile) {
    return cv::Point2d(tile.bottom_right.lon - tile.top_left.lon,
                       tile.top_left.lat - tile.bottom_right.lat);
  };
  const auto largest = std::max_element(
      tiles.begin(), tiles.end(), [&](const MapTile& a, const MapTile& b) {
        return span(a).x * span(a).y < span(b).x * span(b).y;
      });
  GLVL_THROW_ARG(label << ": the mosaic of its " << tiles.size() << " tiles would be "
                       << mosaic.GetRasterXSize() << " x " << mosaic.GetRasterYSize() << " px, "
                       << std::setprecision(3) << mosaic_pixels / tile_pixels
                       << " times the tiles' own pixels (at most " << kMaxMosaicPerTilePixel
                       << "): check the corners of tile '" << largest->path << "', which spans "
                       << span(*largest).y << " deg of latitude and " << span(*largest).x
                       << " of longitude, and of tiles far from the others; tiles of very "
                          "different resolutions are mosaicked at the finest one");
}

GeoMap GeoMap::FromTiles(const std::string& label, const std::vector<MapTile>& tiles) {
  GLVL_CHECK_ARG(!tiles.empty(), label << ": no tiles");
  RegisterGdalDrivers();
  auto impl = std::make_shared<Impl>();
  impl->path = label;
  impl->tile_count = static_cast<int>(tiles.size());
  std::vector<MapTile> present;
  GeoBounds extent{90, 180, -90, -180};
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    CheckCorners(tiles[i].top_left, tiles[i].bottom_right,
                 GLVL_MESSAGE(label << ": tile " << i << " '" << tiles[i].path << "'"));
    extent.min_lat = std::min(extent.min_lat, tiles[i].bottom_right.lat);
    extent.max_lat = std::max(extent.max_lat, tiles[i].top_left.lat);
    extent.min_lon = std::min(extent.min_lon, tiles[i].top_left.lon);
    extent.max_lon = std::max(extent.max_lon, tiles[i].bottom_right.lon);
    if (fs::exists(tiles[i].path)) {
      present.push_back(tiles[i]);
    } else {
      impl->missing_tiles.push_back(tiles[i].path);
    }
  }
  GLVL_CHECK_IO(!present.empty(), label << ": none of the " << tiles.size()
                                        << " listed tiles exists (first: '" << tiles.front().path
                                        << "')");
  impl->memory_folder = NewMemoryFolder();
  double tile_pixels = 0;
  impl->dataset = BuildMosaic(present, extent, impl->memory_folder, label, &tile_pixels);
  CheckMosaicSize(*impl->dataset, tiles, tile_pixels * tiles.size() / present.size(), label);
  impl->cache_on_read = true;
  impl->Init("");
  return GeoMap(std::move(impl));
}

GeoMap GeoMap::FromCorners(const std::string& image_path, const LatLon& lower_left,
                           const LatLon& upper_right) {
  GLVL_CHECK_IO(fs::exists(image_path), "map '" << image_path << "': no such file");
  const MapTile tile{
      image_path, {upper_right.lat, lower_left.lon}, {lower_left.lat, upper_right.lon}};
  CheckCorners(tile.top_left, tile.bottom_right, "map '" + image_path + "'");
  return FromTiles(image_path, {tile});
}

const std::string& GeoMap::path() const { return impl_->path; }
int GeoMap::width() const { return impl_->dataset->GetRasterXSize(); }
int GeoMap::height() const { return impl_->dataset->GetRasterYSize(); }
int GeoMap::channels() const { return static_cast<int>(impl_->bands.size()); }
const CrsTransform& GeoMap::crs() const { return *impl_->crs; }
const GeoTransform& GeoMap::geo_transform() const { return impl_->geo_transform; }
int GeoMap::tile_count() const { return impl_->tile_count; }
const std::vector<std::string>& GeoMap::missing_tiles() const { return impl_->missing_tiles; }

LatLon GeoMap::PixelToWgs84(const cv::Point2d& pixel) const {
  return impl_->crs->ToWgs84(impl_->geo_transform.Apply(pixel));
}

cv::Point2d GeoMap::Wgs84ToPixel(const LatLon& position) const {
  return impl_->geo_transform.Inverse(impl_->crs->FromWgs84(position));
}

bool GeoMap::Contains(const cv::Point2d& pixel) const {
  return pixel.x >= -0.5 && pixel.y >= -0.5 && pixel.x < width() - 0.5 && pixel.y < height() - 0.5;
}

cv::Point2d GeoMap::ground_resolution() const {
  const cv::Point2d centre((width() - 1) / 2.0, (height() - 1) / 2.0);
  const LatLon origin = PixelToWgs84(centre);
  return {GeodesicDistance(origin, PixelToWgs84(centre + cv::Point2d(1, 0))),
          GeodesicDistance(origin, PixelToWgs84(centre + cv::Point2d(0, 1)))};
}

double GeoMap::meters_per_pixel() const {
  const cv::Point2d resolution = ground_resolution();
  return std::sqrt(resolution.x * resolution.y);
}

GeoBounds GeoMap::extent() const {
  // The raster outline (pixel corners), 16 points per edge: in another CRS the edges curve.
  GeoBounds bounds{90, 180, -90, -180};
  const double x0 = -0.5, y0 = -0.5, x1 = width() - 0.5, y1 = height() - 0.5;
  constexpr int kSteps = 16;
  for (int i = 0; i <= kSteps; ++i) {
    const double t = static_cast<double>(i) / kSteps;
    const double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
    for (const cv::Point2d& pixel :
         {cv::Point2d(x, y0), cv::Point2d(x, y1), cv::Point2d(x0, y), cv::Point2d(x1, y)}) {
      const LatLon p = PixelToWgs84(pixel);
      bounds.min_lat = std::min(bounds.min_lat, p.lat);
      bounds.max_lat = std::max(bounds.max_lat, p.lat);
      bounds.min_lon = std::min(bounds.min_lon, p.lon);
      bounds.max_lon = std::max(bounds.max_lon, p.lon);
    }
  }
  return bounds;
}

bool GeoMap::MayHaveData(const cv::Rect& window) const {
  const cv::Rect on_map = window & cv::Rect(0, 0, width(), height());
  if (on_map.empty()) return false;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  GdalErrorScope errors;
  GDALRasterBand* band = impl_->dataset->GetRasterBand(impl_->bands.front());
  const int status = band->GetDataCoverageStatus(on_map.x, on_map.y, on_map.width,
                                                 on_map.height, 0, nullptr);
  return status != GDAL_DATA_COVERAGE_STATUS_EMPTY;
}

cv::Mat MapPatch::Gray() const {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

MapPatch GeoMap::Read(const cv::Rect& window, const cv::Size& size) const {
  GLVL_CHECK_ARG(window.width > 0 && window.height > 0,
                 "map '" << path() << "': empty read window " << window);
  GLVL_CHECK_ARG(size.width > 0 && size.height > 0,
                 "map '" << path() << "': empty read size " << size);
  const int channels = this->channels();
  MapPatch patch;
  patch.image = cv::Mat::zeros(size, CV_MAKETYPE(CV_8U, channels));
  patch.mask = cv::Mat::zeros(size, CV_8UC1);

  // Output columns [u0, u1) and rows [v0, v1) whose footprint lies on the raster.
  const double sx = static_cast<double>(window.width) / size.width;
  const double sy = static_cast<double>(window.height) / size.height;
  constexpr double kEps = 1e-9;
  const int u0 = std::max(0, static_cast<int>(std::ceil((0 - window.x) / sx - kEps)));
  const int v0 = std::max(0, static_cast<int>(std::ceil((0 - window.y) / sy - kEps)));
  const int u1 =
      std::min(size.width, static_cast<int>(std::floor((width() - window.x) / sx + kEps)));
  const int v1 =
      std::min(size.height, static_cast<int>(std::floor((height() - window.y) / sy + kEps)));
  if (u1 <= u0 || v1 <= v0) return patch;

  const int out_w = u1 - u0, out_h = v1 - v0;
  GDALRasterIOExtraArg extra;
  INIT_RASTERIO_EXTRA_ARG(extra);
  extra.eResampleAlg = (sx > 1 || sy > 1) ? GRIORA_Average : GRIORA_Cubic;
  extra.bFloatingPointWindowValidity = TRUE;
  extra.dfXOff = window.x + u0 * sx;
  extra.dfYOff = window.y + v0 * sy;
  extra.dfXSize = out_w * sx;
  extra.dfYSize = out_h * sy;
  const int x_off = static_cast<int>(std::floor(extra.dfXOff + kEps));
  const int y_off = static_cast<int>(std::floor(extra.dfYOff + kEps));
  const int x_size = std::min(
      width() - x_off, static_cast<int>(std::ceil(extra.dfXOff + extra.dfXSize - kEps)) - x_off);
  const int y_size = std::min(
      height() - y_off, static_cast<int>(std::ceil(extra.dfYOff + extra.dfYSize - kEps)) - y_off);

  cv::Mat pixels(out_h, out_w, CV_32FC(channels));
  cv::Mat valid(out_h, out_w, CV_8UC1);
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->cache_on_read) impl_->CacheMosaic();
    GdalErrorScope errors;
    std::vector<int> bands = impl_->bands;
    CPLErr status = impl_->dataset->RasterIO(
        GF_Read, x_off, y_off, x_size, y_size, pixels.data, out_w, out_h, GDT_Float32, channels,
        bands.data(), sizeof(float) * channels, pixels.step[0], sizeof(float), &extra);
    if (status == CE_None) {
      // The mask of the first band covers alpha, nodata and per-dataset masks alike.
      GDALRasterBand* mask_band = impl_->dataset->GetRasterBand(bands[0])->GetMaskBand();
      GDALRasterIOExtraArg mask_extra = extra;
      mask_extra.eResampleAlg = GRIORA_NearestNeighbour;
      status = mask_band->RasterIO(GF_Read, x_off, y_off, x_size, y_size, valid.data, out_w, out_h,
                                   GDT_Byte, 0, valid.step[0], &mask_extra);
    }
    GLVL_CHECK_IO(status == CE_None, "map '" << path() << "': cannot read window " << window
                                             << GdalErrorScope::LastMessage());
  }
  // Stretch each band to 8 bits (identity for 8-bit data).
  std::vector<cv::Mat> planes;
  cv::split(pixels, planes);
  for (int c = 0; c < channels; ++c) {
    const auto [low, high] = impl_->band_range[c];
    planes[c].convertTo(planes[c], CV_8U, 255.0 / (high - low), -low * 255.0 / (high - low));
  }
  cv::Mat image;
  cv::merge(planes, image);
  const cv::Rect target(u0, v0, out_w, out_h);
  image.copyTo(patch.image(target));
  cv::Mat binary = valid > 0;
  binary.copyTo(patch.mask(target));
  patch.image.setTo(0, patch.mask == 0);
  return patch;
}

}  // namespace glvl
