// georef layer: GeoMap, WGS 84 positions, geodesy and tiling.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>
#include <sstream>

#include "common.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/georef/geodesy.h"
#include "libglvl/georef/tiling.h"
#include "libglvl/util/check.h"

namespace glvl::python {
namespace {

using namespace pybind11::literals;
using ReleaseGil = py::call_guard<py::gil_scoped_release>;

std::string Repr(double value) { return py::repr(py::float_(value)); }

std::string LatLonRepr(const LatLon& p) {
  return "LatLon(lat=" + Repr(p.lat) + ", lon=" + Repr(p.lon) + ")";
}

// An Nx2 float64 array from any array-like; `what` names it in messages.
py::array_t<double, py::array::c_style | py::array::forcecast> PointsFromNumpy(
    const py::object& object, const char* what) {
  auto points = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
  if (!points) throw py::type_error(std::string(what) + " must be an Nx2 array of numbers");
  GLVL_CHECK_ARG(points.ndim() == 2 && points.shape(1) == 2,
                 what << " must be an Nx2 array, got " << points.ndim() << " dimensions");
  return points;
}

// Applies `function` to each row of an Nx2 array, the GIL released.
template <typename Function>
py::array MapRows(const py::object& object, const char* what, Function function) {
  const auto input = PointsFromNumpy(object, what);
  const py::ssize_t n = input.shape(0);
  py::array_t<double> output({n, py::ssize_t{2}});
  const double* in = input.data();
  double* out = output.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) function(in + 2 * i, out + 2 * i);
  }
  return std::move(output);
}

TilingOptions TilingOptionsFromDict(const py::dict& dict) {
  Config block = ConfigFromPython(dict, "<TilingOptions>");
  return TilingOptions::FromConfig(block);
}

py::tuple RectTuple(const cv::Rect& rect) {
  return py::make_tuple(rect.x, rect.y, rect.width, rect.height);
}

// GeoMap's reads, conversions and writes.
void DefGeoMapMethods(py::class_<GeoMap>& geo_map) {
  geo_map
      .def(
          "pixel_to_wgs84",
          [](const GeoMap& map, double x, double y) {
            return map.PixelToWgs84({x, y});
          },
          "x"_a, "y"_a, ReleaseGil(), "The WGS 84 position of map pixel (x, y).")
      .def(
          "wgs84_to_pixel",
          [](const GeoMap& map, double lat, double lon) {
            const cv::Point2d pixel = map.Wgs84ToPixel({lat, lon});
            return std::make_pair(pixel.x, pixel.y);
          },
          "lat"_a, "lon"_a, ReleaseGil(), "The map pixel (x, y) of a WGS 84 position.")
      .def(
          "pixels_to_wgs84",
          [](const GeoMap& map, const py::object& pixels) {
            return MapRows(pixels, "pixels", [&](const double* in, double* out) {
              const LatLon p = map.PixelToWgs84({in[0], in[1]});
              out[0] = p.lat;
              out[1] = p.lon;
            });
          },
          "pixels"_a, "Nx2 (x, y) map pixels to an Nx2 float64 array of (lat, lon).")
      .def(
          "wgs84_to_pixels",
          [](const GeoMap& map, const py::object& positions) {
            return MapRows(positions, "positions", [&](const double* in, double* out) {
              const cv::Point2d pixel = map.Wgs84ToPixel({in[0], in[1]});
              out[0] = pixel.x;
              out[1] = pixel.y;
            });
          },
          "positions"_a, "Nx2 (lat, lon) to an Nx2 float64 array of (x, y) map pixels.")
      .def(
          "contains",
          [](const GeoMap& map, double x, double y) {
            return map.Contains({x, y});
          },
          "x"_a, "y"_a, "True when pixel (x, y) lies on the raster (it may be a hole).")
      .def(
          "read_patch",
          [](const GeoMap& map, int x, int y, int width, int height,
             std::optional<std::pair<int, int>> size) {
            const cv::Rect window(x, y, width, height);
            const cv::Size out = size ? cv::Size(size->first, size->second) : window.size();
            MapPatch patch;
            {
              py::gil_scoped_release release;
              patch = map.Read(window, out);
            }
            return py::make_tuple(NumpyFromMat(patch.image), NumpyFromMat(patch.mask));
          },
          "x"_a, "y"_a, "width"_a, "height"_a, "size"_a = py::none(),
          "Reads the window of map pixels at column x, row y, `width` x `height` (it may reach "
          "past the map), resampled to `size` = (width, height) when given (area averaging when "
          "shrinking, bicubic when enlarging). Returns (image, mask): image HxWx3 uint8 in BGR "
          "order (HxW for a one-band map), mask HxW uint8, 255 where the map has data. The arrays "
          "share the C++ buffers (no copy; their base is a capsule). ValueError for an empty "
          "window or size, RuntimeError when GDAL fails.")
      .def("__repr__", [](const GeoMap& map) {
        std::ostringstream out;
        out << "GeoMap('" << map.path() << "', " << map.width() << " x " << map.height() << " px, "
            << map.channels() << " channels, " << map.crs().Name() << ", " << map.meters_per_pixel()
            << " m/px)";
        return out.str();
      });
}

// Coordinates and geodesy: LatLon, the geodesic functions, LocalEnu, GeoBounds.
void BindCoordinates(py::module_& m) {
  py::class_<LatLon>(m, "LatLon",
                     "A WGS 84 position in degrees, with named fields (latitude first is the "
                     "geodesists' order, longitude first the GIS order). Unpacks as "
                     "`lat, lon = position`; a (lat, lon) tuple is accepted wherever a LatLon is.")
      .def(py::init<>())
      .def(py::init([](double lat, double lon) {
             return LatLon{lat, lon};
           }),
           "lat"_a, "lon"_a)
      .def(py::init([](const py::tuple& pair) {
             GLVL_CHECK_ARG(pair.size() == 2,
                            "a LatLon tuple must be (lat, lon), got " << pair.size() << " items");
             return LatLon{pair[0].cast<double>(), pair[1].cast<double>()};
           }),
           "lat_lon"_a)
      .def_readwrite("lat", &LatLon::lat, "Degrees north, [-90, 90].")
      .def_readwrite("lon", &LatLon::lon, "Degrees east, [-180, 180].")
      .def("__iter__", [](const LatLon& p) { return py::iter(py::make_tuple(p.lat, p.lon)); })
      .def("__len__", [](const LatLon&) { return 2; })
      .def("__eq__",
           [](const LatLon& a, const LatLon& b) { return a.lat == b.lat && a.lon == b.lon; })
      .def("__repr__", &LatLonRepr);
  py::implicitly_convertible<py::tuple, LatLon>();

  m.def("geodesic_distance", &GeodesicDistance, "a"_a, "b"_a,
        "Geodesic distance in metres between two WGS 84 positions (GeographicLib).");
  m.def("geodesic_azimuth", &GeodesicAzimuth, "a"_a, "b"_a,
        "Initial azimuth of the geodesic from a to b, degrees clockwise from north, [0, 360).");
  m.def("geodesic_destination", &GeodesicDestination, "origin"_a, "azimuth_deg"_a, "distance_m"_a,
        "The point distance_m metres from origin along azimuth_deg.");

  py::class_<LocalEnu>(m, "LocalEnu",
                       "A local east-north frame tangent to the WGS 84 ellipsoid at `origin`, in "
                       "metres.")
      .def(py::init<const LatLon&>(), "origin"_a)
      .def_property_readonly("origin", &LocalEnu::origin)
      .def(
          "forward",
          [](const LocalEnu& enu, const LatLon& position) {
            const cv::Point2d en = enu.Forward(position);
            return py::make_tuple(en.x, en.y);
          },
          "position"_a, "(east, north) in metres of a WGS 84 position.")
      .def(
          "reverse",
          [](const LocalEnu& enu, double east, double north) {
            return enu.Reverse({east, north});
          },
          "east"_a, "north"_a, "The WGS 84 position at (east, north) metres.");

  py::class_<GeoBounds>(m, "GeoBounds", "A WGS 84 bounding box in degrees.")
      .def(py::init<>())
      .def_readwrite("min_lat", &GeoBounds::min_lat)
      .def_readwrite("min_lon", &GeoBounds::min_lon)
      .def_readwrite("max_lat", &GeoBounds::max_lat)
      .def_readwrite("max_lon", &GeoBounds::max_lon)
      .def("contains", &GeoBounds::Contains, "position"_a)
      .def("to_dict",
           [](const GeoBounds& b) {
             return py::dict("min_lat"_a = b.min_lat, "min_lon"_a = b.min_lon,
                             "max_lat"_a = b.max_lat, "max_lon"_a = b.max_lon);
           })
      .def("__repr__", [](const GeoBounds& b) {
        return "GeoBounds(min_lat=" + Repr(b.min_lat) + ", min_lon=" + Repr(b.min_lon) +
               ", max_lat=" + Repr(b.max_lat) + ", max_lon=" + Repr(b.max_lon) + ")";
      });
}

// GeoMap: a geo-referenced raster.
void BindGeoMap(py::module_& m) {
  py::class_<GeoMap> geo_map = py::class_<GeoMap>(m, "GeoMap",
                     "A geo-referenced raster map read through GDAL: a GeoTIFF or any GDAL raster "
                     "with a geotransform and CRS (or a world file), a VRT, or a tile-set CSV "
                     "(path ending in .csv). Pixel coordinates use OpenCV's convention: (0, 0) is "
                     "the centre of the top-left pixel. Reads are windowed, so large maps are read "
                     "one patch at a time; the GIL is released while GDAL reads.")
      .def(py::init([](const std::filesystem::path& path, const std::string& crs) {
             return GeoMap::Open(path.string(), GeoMapOptions{crs});
           }),
           "path"_a, "crs"_a = "", ReleaseGil(),
           "Opens a map. `crs` gives the CRS of a raster that has none (a world file without "
           ".prj) or overrides it (\"EPSG:32615\", WKT, PROJ). RuntimeError when the file is "
           "missing or unreadable, ValueError when it is not geo-referenced.")
      .def_static(
          "from_tiles",
          [](const std::filesystem::path& csv_path) {
            return GeoMap::FromTileCsv(csv_path.string());
          },
          "csv_path"_a, ReleaseGil(),
          "Opens a tile set: a CSV with Filename, Top_left_lat, Top_left_lon, Bottom_right_lat, "
          "Bottom_right_lon, mosaicked in EPSG:4326; absent tiles are holes (missing_tiles).")
      .def_static(
          "from_corners",
          [](const std::filesystem::path& image_path, const LatLon& lower_left,
             const LatLon& upper_right) {
            return GeoMap::FromCorners(image_path.string(), lower_left, upper_right);
          },
          "image_path"_a, "lower_left"_a, "upper_right"_a, ReleaseGil(),
          "Opens a plain image spanning the given WGS 84 corners.")
      .def_property_readonly("path", &GeoMap::path)
      .def_property_readonly("width", &GeoMap::width)
      .def_property_readonly("height", &GeoMap::height)
      .def_property_readonly("channels", &GeoMap::channels,
                             "Channels of the patches read_patch returns: 3 (BGR) or 1 (gray).")
      .def_property_readonly(
          "crs", [](const GeoMap& map) { return map.crs().Name(); },
          "The CRS name, e.g. 'WGS 84 / UTM zone 15N'.")
      .def_property_readonly(
          "crs_authority", [](const GeoMap& map) { return map.crs().Authority(); },
          "'EPSG:32615', or '' when OGR finds no authority code.")
      .def_property_readonly("crs_wkt", [](const GeoMap& map) { return map.crs().Wkt(); })
      .def_property_readonly(
          "geo_transform", [](const GeoMap& map) { return map.geo_transform().gdal(); },
          "GDAL's six geotransform coefficients (GDAL's pixel-corner convention).")
      .def_property_readonly("resolution", &GeoMap::meters_per_pixel,
                             "Metres per pixel: the geometric mean of ground_resolution.")
      .def_property_readonly(
          "ground_resolution",
          [](const GeoMap& map) {
            const cv::Point2d r = map.ground_resolution();
            return py::make_tuple(r.x, r.y);
          },
          "(x, y) ground size of one pixel in metres, at the map centre.")
      .def_property_readonly(
          "extent",
          [](const GeoMap& map) {
            py::gil_scoped_release release;
            return map.extent();
          },
          "The WGS 84 bounding box of the whole raster (its edges, densified).")
      .def_property_readonly("tile_count", &GeoMap::tile_count)
      .def_property_readonly("missing_tiles", &GeoMap::missing_tiles);
  DefGeoMapMethods(geo_map);
}

// Tiling: TilingOptions, Patch and tile_map.
void BindTiling(py::module_& m) {
  py::class_<TilingOptions>(m, "TilingOptions",
                            "How a map is cut into overlapping square patches. Built from keyword "
                            "arguments or a dict ({'size': 150, 'stride': 75, 'unit': 'm'}); a "
                            "dict is accepted wherever TilingOptions is.")
      .def(py::init([](double size, double stride, const std::string& unit) {
             return TilingOptionsFromDict(py::dict("size"_a = size, "stride"_a = stride,
                                                   "unit"_a = unit));
           }),
           "size"_a = TilingOptions().size, "stride"_a = TilingOptions().stride,
           "unit"_a = TilingOptions().UnitName())
      .def(py::init(&TilingOptionsFromDict), "options"_a)
      .def_static("from_dict", &TilingOptionsFromDict, "options"_a,
                  "Reads size, stride and unit (absent keys keep their defaults); ValueError on "
                  "an unknown key or an invalid value.")
      .def_readwrite("size", &TilingOptions::size, "Side of a square patch, in `unit`s.")
      .def_readwrite("stride", &TilingOptions::stride,
                     "Distance between neighbouring patch origins, in `unit`s; at most size.")
      .def_property(
          "unit", &TilingOptions::UnitName,
          [](TilingOptions& o, const std::string& unit) {
            Config block;
            block.Set("unit", unit);
            ReadEnum(block, "unit", &o.unit, kTileUnitNames);  // ValueError for another name
          },
          "'m' (metres on the ground) or 'px'.")
      .def("is_valid",
           [](const TilingOptions& options) {
             std::string error;
             return options.IsValid(&error);
           })
      .def("to_dict",
           [](const TilingOptions& o) {
             return DictFromConfig(o.ToConfig());
           })
      .def("__repr__", [](const TilingOptions& o) {
        return "TilingOptions(size=" + Repr(o.size) + ", stride=" + Repr(o.stride) + ", unit='" +
               o.UnitName() + "')";
      });

  py::class_<Patch>(m, "Patch", "One square patch of a map tiling.")
      .def_readonly("id", &Patch::id, "Index in the tiling, row-major.")
      .def_readonly("row", &Patch::row)
      .def_readonly("col", &Patch::col)
      .def_property_readonly(
          "window", [](const Patch& p) { return RectTuple(p.window); },
          "(x, y, width, height) in map pixels.")
      .def_readonly("centre", &Patch::centre, "WGS 84 of the window centre.")
      .def_readonly("corners", &Patch::corners,
                    "WGS 84 of the window's outer corners: top-left, top-right, bottom-right, "
                    "bottom-left.")
      .def(
          "contains",
          [](const Patch& p, double x, double y) {
            return p.Contains({x, y});
          },
          "x"_a, "y"_a)
      .def("__repr__", [](const Patch& p) {
        std::ostringstream out;
        out << "Patch(id=" << p.id << ", row=" << p.row << ", col=" << p.col << ", window=("
            << p.window.x << ", " << p.window.y << ", " << p.window.width << ", " << p.window.height
            << "))";
        return out.str();
      });

  m.def(
      "tile_map",
      [](const GeoMap& map, const py::object& options) {
        const TilingOptions tiling =
            options.is_none() ? TilingOptions()
            : py::isinstance<py::dict>(options)
                ? TilingOptionsFromDict(py::reinterpret_borrow<py::dict>(options))
                : options.cast<TilingOptions>();
        py::gil_scoped_release release;
        return TileMap(map, tiling);
      },
      "map"_a, "options"_a = py::none(),
      "Cuts a map into overlapping patches (the unit of retrieval); the last row and column "
      "end on the map's edge.");
}

}  // namespace

void BindGeoref(py::module_& m) {
  BindCoordinates(m);
  BindGeoMap(m);
  BindTiling(m);
}

}  // namespace glvl::python
