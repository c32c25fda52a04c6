// Shared by the glvl._core binding files: the per-layer Bind functions and the conversions between
// numpy arrays, Python dicts and glvl types.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/util/config.h"

namespace glvl::python {

namespace py = pybind11;

// One function per layer, as pycolmap does; main.cc calls them in layer order.
void BindUtil(py::module_& m);
void BindGeoref(py::module_& m);
void BindCamera(py::module_& m);
void BindFeature(py::module_& m);
void BindPlugins(py::module_& m);
void BindSimulation(py::module_& m);
void BindLocalization(py::module_& m);

// An 8-bit image received from Python: `mat` is a header on `array`'s pixels, not a copy. `array`
// is the caller's array itself when it is already uint8 and C-contiguous, else a contiguous copy
// (for example of the view rgb[..., ::-1]); keep the struct alive while `mat` is used. Both members
// may outlive a released GIL, but the struct must be destroyed with the GIL held.
struct NumpyImage {
  py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> array;
  cv::Mat mat;
};

// Accepts an HxW (gray) or HxWx3 (BGR, OpenCV's channel order) array of dtype uint8 (bool too, as
// 0/1), or HxWx1. `what` names the argument in messages. Throws std::invalid_argument (ValueError)
// for another dtype, number of dimensions or channels, or an empty image; py::type_error when
// `object` is not array-like.
NumpyImage ImageFromNumpy(py::handle object, const char* what);

// A numpy array sharing `mat`'s pixels (no copy): the array's base is a capsule holding a
// reference to the cv::Mat buffer, released when the array is. HxW for one channel, HxWxC for
// more. `mat` is cloned first when it is not continuous. Supports CV_8U, CV_32S, CV_32F, CV_64F.
py::array NumpyFromMat(const cv::Mat& mat);

// A 3x3 matrix as a new float64 numpy array.
py::array NumpyFromMatx33(const cv::Matx33d& matrix);

// A config from Python: a dict (converted to JSON, which is YAML, and parsed; numpy scalars and
// arrays become numbers and lists), or None for an empty config. `source` names it in messages
// ("<dict>: detector: unknown key ..."). Throws py::type_error for another type.
Config ConfigFromPython(py::handle object, const std::string& source = "<dict>");

// A config block as a Python dict: maps become dicts, sequences lists, and plain scalars bool,
// int, float, None or str by their YAML 1.2 core-schema form (quoted scalars stay str).
py::dict DictFromConfig(const Config& config);

// Options from Python, converted explicitly (not with py::implicitly_convertible, which would turn
// a bad dict's ValueError into a TypeError "incompatible function arguments"):
// a Camera, a dict with the keys of a camera file, or the path of one;
Camera CameraFromPython(py::handle object);
// a FrameMeta or a dict of its fields.
FrameMeta FrameMetaFromPython(py::handle object);

}  // namespace glvl::python
