#include "libglvl/camera/frame_meta.h"

#include <cmath>
#include <cpl_minixml.h>
#include <gdal_priv.h>

#include <functional>
#include <memory>
#include <sstream>

#include "libglvl/util/check.h"
#include "libglvl/util/csv.h"
#include "libglvl/util/strings.h"

namespace glvl {
namespace {

// The text of the first XMP element or attribute called `name` in `node`'s tree.
std::optional<std::string> FindXmpValue(const CPLXMLNode* node, const std::string& name) {
  for (; node != nullptr; node = node->psNext) {
    if ((node->eType == CXT_Attribute || node->eType == CXT_Element) && name == node->pszValue) {
      for (const CPLXMLNode* child = node->psChild; child; child = child->psNext) {
        if (child->eType == CXT_Text) return std::string(child->pszValue);
      }
    }
    if (auto found = FindXmpValue(node->psChild, name)) return found;
  }
  return std::nullopt;
}

std::optional<double> ToNumber(const std::optional<std::string>& text) {
  double value = 0;
  if (text && ParseDouble(*text, &value)) return value;
  return std::nullopt;
}

}  // namespace

bool FrameMeta::HasValidPrior() const {
  return prior_lat && prior_lon && prior_radius_m && std::abs(*prior_lat) <= 90 &&
         std::abs(*prior_lon) <= 180 && *prior_radius_m > 0;
}

void FrameMeta::Update(const FrameMeta& other) {
  if (other.rel_alt_m) rel_alt_m = other.rel_alt_m;
  if (other.yaw_deg) yaw_deg = other.yaw_deg;
  if (other.pitch_deg) pitch_deg = other.pitch_deg;
  if (other.roll_deg) roll_deg = other.roll_deg;
  if (other.focal_35mm) focal_35mm = other.focal_35mm;
  if (other.prior_lat) {
    prior_lat = other.prior_lat;
    prior_lon = other.prior_lon;
    prior_radius_m = other.prior_radius_m;
  }
}

std::string FrameMeta::ToString() const {
  std::ostringstream out;
  const auto add = [&](const char* name, const std::optional<double>& value) {
    if (value) out << (out.tellp() > 0 ? " " : "") << name << "=" << *value;
  };
  add("rel_alt_m", rel_alt_m);
  add("yaw_deg", yaw_deg);
  add("pitch_deg", pitch_deg);
  add("roll_deg", roll_deg);
  add("focal_35mm", focal_35mm);
  add("prior_lat", prior_lat);
  add("prior_lon", prior_lon);
  add("prior_radius_m", prior_radius_m);
  return out.tellp() > 0 ? out.str() : "none";
}

FrameMeta ReadImageMeta(const std::string& image_path) {
  GDALAllRegister();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  GDALDatasetUniquePtr dataset(
      GDALDataset::Open(image_path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  CPLPopErrorHandler();
  GLVL_CHECK_IO(dataset != nullptr, "cannot open image '" << image_path << "'");
  FrameMeta meta;
  if (const char* focal = dataset->GetMetadataItem("EXIF_FocalLengthIn35mmFilm")) {
    meta.focal_35mm = ToNumber(std::string(focal));
    if (meta.focal_35mm && *meta.focal_35mm <= 0) meta.focal_35mm.reset();
  }
  char** xmp = dataset->GetMetadata("xml:XMP");
  if (xmp != nullptr && xmp[0] != nullptr) {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    std::unique_ptr<CPLXMLNode, decltype(&CPLDestroyXMLNode)> tree(CPLParseXMLString(xmp[0]),
                                                                   CPLDestroyXMLNode);
    CPLPopErrorHandler();
    if (tree) {
      meta.rel_alt_m = ToNumber(FindXmpValue(tree.get(), "drone-dji:RelativeAltitude"));
      meta.yaw_deg = ToNumber(FindXmpValue(tree.get(), "drone-dji:GimbalYawDegree"));
      meta.pitch_deg = ToNumber(FindXmpValue(tree.get(), "drone-dji:GimbalPitchDegree"));
      meta.roll_deg = ToNumber(FindXmpValue(tree.get(), "drone-dji:GimbalRollDegree"));
    }
  }
  return meta;
}

std::map<std::string, FrameMeta> ReadFrameMetaCsv(const std::string& csv_path) {
  const CsvTable table = CsvTable::Read(csv_path);
  const int frame = table.Column({"frame", "filename", "name"});
  const int alt = table.FindColumn({"rel_alt_m", "altitude", "height"});
  const int yaw = table.FindColumn({"yaw_deg", "yaw", "heading"});
  const int pitch = table.FindColumn({"pitch_deg", "pitch"});
  const int roll = table.FindColumn({"roll_deg", "roll"});
  const int prior_lat = table.FindColumn({"prior_lat"});
  const int prior_lon = table.FindColumn({"prior_lon"});
  const int prior_sigma = table.FindColumn({"prior_sigma_m"});
  GLVL_CHECK_ARG(alt >= 0 || yaw >= 0 || pitch >= 0 || roll >= 0 || prior_lat >= 0,
                 csv_path << ": no metadata column; expected any of rel_alt_m, yaw_deg, pitch_deg, "
                          << "roll_deg, prior_lat; the header has: " << Join(table.columns()));
  GLVL_CHECK_ARG((prior_lat >= 0) == (prior_lon >= 0) && (prior_lat >= 0) == (prior_sigma >= 0),
                 csv_path << ": a prior needs the three columns prior_lat, prior_lon and "
                          << "prior_sigma_m; the header has: " << Join(table.columns()));
  std::map<std::string, FrameMeta> metas;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const auto read = [&](int column) -> std::optional<double> {
      if (column < 0 || Trim(table.Text(row, column)).empty()) return std::nullopt;
      return table.Number(row, column);
    };
    FrameMeta meta;
    meta.rel_alt_m = read(alt);
    meta.yaw_deg = read(yaw);
    meta.pitch_deg = read(pitch);
    meta.roll_deg = read(roll);
    meta.prior_lat = read(prior_lat);
    meta.prior_lon = read(prior_lon);
    const std::optional<double> sigma = read(prior_sigma);
    GLVL_CHECK_ARG(meta.prior_lat.has_value() == meta.prior_lon.has_value() &&
                       meta.prior_lat.has_value() == sigma.has_value(),
                   csv_path << ":" << table.Line(row)
                            << ": prior_lat, prior_lon and prior_sigma_m are set together or not "
                               "at all");
    if (sigma) {
      meta.prior_radius_m = kPriorSigmas * *sigma;
      GLVL_CHECK_ARG(meta.HasValidPrior(),
                     csv_path << ":" << table.Line(row) << ": prior " << *meta.prior_lat << ", "
                              << *meta.prior_lon << " +- " << *sigma
                              << " m: need |lat| <= 90, |lon| <= 180 and sigma > 0");
    }
    const std::string& name = table.Text(row, frame);
    GLVL_CHECK_ARG(!name.empty(), csv_path << ":" << table.Line(row) << ": empty frame name");
    metas[name] = meta;
  }
  return metas;
}

}  // namespace glvl
