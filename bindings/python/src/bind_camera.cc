// camera layer: Camera intrinsics, FrameMeta, and reading frames from files.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common.h"
#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl::python {
namespace {

using namespace pybind11::literals;
using ReleaseGil = py::call_guard<py::gil_scoped_release>;

Camera CameraFromDict(const py::dict& dict) {
  Config block = ConfigFromPython(dict, "<Camera>");
  return Camera::FromConfig(block);
}

// The FrameMeta fields, in declaration order, for dicts and messages.
struct MetaField {
  const char* name;
  std::optional<double> FrameMeta::*member;
};
const MetaField kMetaFields[] = {
    {"rel_alt_m", &FrameMeta::rel_alt_m},   {"yaw_deg", &FrameMeta::yaw_deg},
    {"pitch_deg", &FrameMeta::pitch_deg},   {"roll_deg", &FrameMeta::roll_deg},
    {"focal_35mm", &FrameMeta::focal_35mm}, {"prior_lat", &FrameMeta::prior_lat},
    {"prior_lon", &FrameMeta::prior_lon},   {"prior_radius_m", &FrameMeta::prior_radius_m},
};

FrameMeta FrameMetaFromDict(const py::dict& dict) {
  FrameMeta meta;
  for (const auto& [key, value] : dict) {
    const std::string name = py::str(key);
    const MetaField* field = nullptr;
    for (const MetaField& candidate : kMetaFields) {
      if (name == candidate.name) field = &candidate;
    }
    if (field == nullptr) {
      std::vector<std::string> names;
      for (const MetaField& candidate : kMetaFields) names.push_back(candidate.name);
      GLVL_THROW_ARG("FrameMeta: unknown key '" << name << "'; known keys: " << Join(names));
    }
    if (value.is_none()) continue;
    try {
      meta.*(field->member) = value.cast<double>();
    } catch (const py::cast_error&) {
      GLVL_THROW_ARG("FrameMeta." << name << " = " << std::string(py::repr(value))
                                  << ", expected a number or None");
    }
  }
  return meta;
}

py::dict FrameMetaToDict(const FrameMeta& meta) {
  py::dict dict;
  for (const MetaField& field : kMetaFields) {
    const std::optional<double>& value = meta.*(field.member);
    dict[field.name] = value ? py::object(py::float_(*value)) : py::none();
  }
  return dict;
}

std::string Repr(double value) { return py::repr(py::float_(value)); }

}  // namespace

Camera CameraFromPython(py::handle object) {
  if (py::isinstance<Camera>(object)) return object.cast<Camera>();
  if (py::isinstance<py::dict>(object))
    return CameraFromDict(py::reinterpret_borrow<py::dict>(object));
  if (py::isinstance<py::str>(object) ||
      py::isinstance(object, py::module_::import("os").attr("PathLike"))) {
    return Camera::Load(py::str(py::module_::import("os").attr("fspath")(object)));
  }
  throw py::type_error("a camera must be a Camera, a dict or a camera file path, got " +
                       std::string(py::str(py::type::handle_of(object).attr("__name__"))));
}

FrameMeta FrameMetaFromPython(py::handle object) {
  if (py::isinstance<FrameMeta>(object)) return object.cast<FrameMeta>();
  if (py::isinstance<py::dict>(object)) {
    return FrameMetaFromDict(py::reinterpret_borrow<py::dict>(object));
  }
  throw py::type_error("frame metadata must be a FrameMeta or a dict, got " +
                       std::string(py::str(py::type::handle_of(object).attr("__name__"))));
}
namespace {

// Camera: the pinhole model and its file formats.
void BindCameraModel(py::module_& m) {
  py::class_<Camera>(
      m, "Camera",
      "Pinhole intrinsics with radial distortion (OpenCV's model), for images of "
      "width x height pixels; the localizer scales them to each frame's size. "
      "Built from keyword arguments, a dict with the keys of a camera YAML file "
      "(width, height, fx, fy, cx, cy required; k1, k2 default 0), or "
      "Camera.load(path). Wherever glvl takes a camera, a dict or a camera file path will do.")
      .def(py::init([](int width, int height, double fx, double fy, double cx, double cy, double k1,
                       double k2) { return Camera{width, height, fx, fy, cx, cy, k1, k2}; }),
           // Not keyword-only: pybind11 2.10 never converts (int -> float) keyword-only arguments
           // of an overloaded function.
           "width"_a = 0, "height"_a = 0, "fx"_a = 0.0, "fy"_a = 0.0, "cx"_a = 0.0, "cy"_a = 0.0,
           "k1"_a = 0.0, "k2"_a = 0.0)
      .def(py::init(&CameraFromDict), "camera"_a)
      .def_static("from_dict", &CameraFromDict, "camera"_a,
                  "ValueError on a missing or unknown key or an invalid camera.")
      .def_static(
          "load", [](const std::filesystem::path& path) { return Camera::Load(path.string()); },
          "path"_a, "Loads a camera YAML or JSON file.")
      .def_static("from_focal_35mm", &Camera::FromFocal35mm, "width"_a, "height"_a, "focal_35mm"_a,
                  "From a 35 mm equivalent focal length (EXIF FocalLengthIn35mmFilm); principal "
                  "point at the centre.")
      .def_readwrite("width", &Camera::width)
      .def_readwrite("height", &Camera::height)
      .def_readwrite("fx", &Camera::fx, "Focal length along x, pixels.")
      .def_readwrite("fy", &Camera::fy, "Focal length along y, pixels.")
      .def_readwrite("cx", &Camera::cx,
                     "Principal point x, pixels ((0, 0) = centre of the top-left pixel).")
      .def_readwrite("cy", &Camera::cy, "Principal point y, pixels.")
      .def_readwrite("k1", &Camera::k1, "Radial distortion r^2 coefficient.")
      .def_readwrite("k2", &Camera::k2, "Radial distortion r^4 coefficient.")
      .def("resized", &Camera::Resized, "width"_a, "height"_a,
           "The same camera for the image resized to width x height (same aspect ratio within "
           "1%, else ValueError).")
      .def_property_readonly(
          "K", [](const Camera& camera) { return NumpyFromMatx33(camera.K()); },
          "The 3x3 intrinsic matrix (float64).")
      .def_property_readonly("has_distortion", &Camera::HasDistortion)
      .def("is_valid",
           [](const Camera& camera) {
             std::string error;
             return camera.IsValid(&error);
           })
      .def(
          "to_dict",
          [](const Camera& camera) {
            Config block;
            camera.WriteTo(&block);
            return DictFromConfig(block);
          },
          "The keys of a camera file.")
      .def("__eq__",
           [](const Camera& a, const Camera& b) {
             return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
                    a.cx == b.cx && a.cy == b.cy && a.k1 == b.k1 && a.k2 == b.k2;
           })
      .def("__repr__", [](const Camera& c) {
        return "Camera(width=" + std::to_string(c.width) + ", height=" + std::to_string(c.height) +
               ", fx=" + Repr(c.fx) + ", fy=" + Repr(c.fy) + ", cx=" + Repr(c.cx) +
               ", cy=" + Repr(c.cy) + ", k1=" + Repr(c.k1) + ", k2=" + Repr(c.k2) + ")";
      });
}

// FrameMeta: what is known about a frame besides its pixels.
void BindFrameMeta(py::module_& m) {
  py::class_<FrameMeta>(m, "FrameMeta",
                        "What a flight controller knows about a frame without satellite "
                        "navigation. Every field is optional (None); the localizer uses what is "
                        "there and searches over the rest. Built from keyword arguments or a "
                        "dict. Wherever glvl takes a FrameMeta, a dict will do.")
      .def(py::init([](std::optional<double> rel_alt_m, std::optional<double> yaw_deg,
                       std::optional<double> pitch_deg, std::optional<double> roll_deg,
                       std::optional<double> focal_35mm, std::optional<double> prior_lat,
                       std::optional<double> prior_lon, std::optional<double> prior_radius_m) {
             return FrameMeta{rel_alt_m, yaw_deg,   pitch_deg, roll_deg,
                              focal_35mm, prior_lat, prior_lon, prior_radius_m};
           }),
           "rel_alt_m"_a = py::none(), "yaw_deg"_a = py::none(), "pitch_deg"_a = py::none(),
           "roll_deg"_a = py::none(), "focal_35mm"_a = py::none(), "prior_lat"_a = py::none(),
           "prior_lon"_a = py::none(), "prior_radius_m"_a = py::none())
      .def(py::init(&FrameMetaFromDict), "meta"_a)
      .def_static("from_dict", &FrameMetaFromDict, "meta"_a,
                  "ValueError on an unknown key or a value that is not a number or None.")
      .def_readwrite("rel_alt_m", &FrameMeta::rel_alt_m,
                     "Height above the ground, metres (barometer / take-off).")
      .def_readwrite("yaw_deg", &FrameMeta::yaw_deg,
                     "Camera heading: image up, clockwise from north, degrees.")
      .def_readwrite("pitch_deg", &FrameMeta::pitch_deg,
                     "Camera pitch, -90 = looking straight down.")
      .def_readwrite("roll_deg", &FrameMeta::roll_deg, "Camera roll, degrees.")
      .def_readwrite("focal_35mm", &FrameMeta::focal_35mm,
                     "EXIF FocalLengthIn35mmFilm (used without a camera).")
      .def_readwrite("prior_lat", &FrameMeta::prior_lat,
                     "Position prior (INS, last GNSS fix): WGS 84 latitude, degrees.")
      .def_readwrite("prior_lon", &FrameMeta::prior_lon, "Its longitude, degrees.")
      .def_readwrite("prior_radius_m", &FrameMeta::prior_radius_m,
                     "The radius in metres the frame centre lies within: only patches reaching "
                     "into it are matched.")
      .def(
          "update",
          [](FrameMeta& meta, const py::object& other) { meta.Update(FrameMetaFromPython(other)); },
          "other"_a, "Fields of `other` that are set replace those of this one.")
      .def("to_dict", &FrameMetaToDict)
      .def("__eq__",
           [](const FrameMeta& a, const FrameMeta& b) {
             for (const MetaField& field : kMetaFields) {
               if (a.*(field.member) != b.*(field.member)) return false;
             }
             return true;
           })
      .def("__repr__", [](const FrameMeta& meta) {
        std::string text;
        for (const MetaField& field : kMetaFields) {
          const std::optional<double>& value = meta.*(field.member);
          if (value)
            text += (text.empty() ? "" : ", ") + std::string(field.name) + "=" + Repr(*value);
        }
        return "FrameMeta(" + text + ")";
      });
}

// Module functions: reading frames, metadata and cameras.
void BindCameraFunctions(py::module_& m) {
  m.def(
      "read_image_meta",
      [](const std::filesystem::path& path) { return ReadImageMeta(path.string()); }, "path"_a,
      ReleaseGil(),
      "The FrameMeta an image file carries in EXIF (FocalLengthIn35mmFilm) and DJI XMP "
      "(RelativeAltitude, Gimbal*Degree); GPS tags are never read. RuntimeError when the file "
      "cannot be opened.");
  m.def(
      "read_frame_meta_csv",
      [](const std::filesystem::path& path) { return ReadFrameMetaCsv(path.string()); }, "path"_a,
      ReleaseGil(),
      "Per-frame metadata from a CSV with a `frame` column and any of rel_alt_m, yaw_deg, "
      "pitch_deg, roll_deg: {frame file name: FrameMeta}.");
  m.def(
      "read_image",
      [](const std::filesystem::path& path, bool gray) {
        GLVL_CHECK_IO(std::filesystem::is_regular_file(path),
                      "cannot read image '" << path.string() << "': no such file");
        cv::Mat image;
        {
          py::gil_scoped_release release;
          image = cv::imread(path.string(), gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
        }
        GLVL_CHECK_IO(!image.empty(), "cannot read image '" << path.string() << "'");
        return NumpyFromMat(image);
      },
      "path"_a, "gray"_a = false,
      "Reads an image file with OpenCV as the glvl-localize tool does: HxWx3 uint8 in BGR order, "
      "or HxW when gray. The array shares the decoded buffer (no copy). RuntimeError when the "
      "file cannot be read.");
}

}  // namespace

void BindCamera(py::module_& m) {
  BindCameraModel(m);
  BindFrameMeta(m);
  BindCameraFunctions(m);
}

}  // namespace glvl::python
