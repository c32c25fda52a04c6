// Conversions between numpy arrays, Python dicts and glvl types (see common.h).
#include <yaml-cpp/yaml.h>

#include <cstring>
#include <regex>
#include <stdexcept>
#include <vector>

#include "common.h"
#include "libglvl/util/check.h"

namespace glvl::python {
namespace {

std::string ShapeString(const py::array& array) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) {
    shape += (i ? ", " : "") + std::to_string(array.shape(i));
  }
  return shape + (array.ndim() == 1 ? ",)" : ")");
}

py::dtype DtypeOfDepth(int depth) {
  switch (depth) {
    case CV_8U:
      return py::dtype::of<std::uint8_t>();
    case CV_32S:
      return py::dtype::of<std::int32_t>();
    case CV_32F:
      return py::dtype::of<float>();
    case CV_64F:
      return py::dtype::of<double>();
    default:
      GLVL_THROW_ARG("cannot convert a cv::Mat of depth " << depth << " to numpy");
  }
}

// A plain (unquoted) YAML scalar as the Python value the YAML 1.2 core schema gives it.
py::object PlainScalar(const std::string& text) {
  static const std::regex kNull("null|Null|NULL|~|");
  static const std::regex kTrue("true|True|TRUE");
  static const std::regex kFalse("false|False|FALSE");
  static const std::regex kInt("[-+]?[0-9]+");
  static const std::regex kFloat("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  static const std::regex kInf("[-+]?\\.(inf|Inf|INF)");
  static const std::regex kNan("\\.(nan|NaN|NAN)");
  if (std::regex_match(text, kNull)) return py::none();
  if (std::regex_match(text, kTrue)) return py::bool_(true);
  if (std::regex_match(text, kFalse)) return py::bool_(false);
  if (std::regex_match(text, kInt)) return py::int_(py::str(text));
  if (std::regex_match(text, kFloat)) return py::float_(std::stod(text));
  if (std::regex_match(text, kInf)) return py::float_(text[0] == '-' ? -HUGE_VAL : HUGE_VAL);
  if (std::regex_match(text, kNan)) return py::float_(std::nan(""));
  return py::str(text);
}

py::object PythonFromYaml(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      py::dict dict;
      for (const auto& item : node)
        dict[py::str(item.first.Scalar())] = PythonFromYaml(item.second);
      return std::move(dict);
    }
    case YAML::NodeType::Sequence: {
      py::list list;
      for (const auto& item : node) list.append(PythonFromYaml(item));
      return std::move(list);
    }
    case YAML::NodeType::Scalar:
      // yaml-cpp tags quoted scalars "!" and plain ones "?".
      return node.Tag() == "!" ? py::str(node.Scalar()) : PlainScalar(node.Scalar());
    default:
      return py::none();
  }
}

}  // namespace

NumpyImage ImageFromNumpy(py::handle object, const char* what) {
  const py::array any = py::array::ensure(object);
  if (!any) {
    throw py::type_error(std::string(what) + " must be a numpy array, got " +
                         std::string(py::str(py::type::handle_of(object).attr("__name__"))));
  }
  const py::dtype dtype = any.dtype();
  if (dtype.kind() == 'U' || dtype.kind() == 'S' || dtype.kind() == 'O' || dtype.kind() == 'V') {
    throw py::type_error(std::string(what) + " must be a numpy array of uint8, got " +
                         std::string(py::str(py::type::handle_of(object).attr("__name__"))));
  }
  const bool is_uint8 = dtype.kind() == 'u' && dtype.itemsize() == 1;
  GLVL_CHECK_ARG(is_uint8 || dtype.kind() == 'b',
                 what << " must have dtype uint8, got " << std::string(py::str(py::handle(dtype)))
                      << " (scale and convert it, e.g. np.clip(x * 255, 0, 255).astype(np.uint8))");
  const bool gray = any.ndim() == 2 || (any.ndim() == 3 && any.shape(2) == 1);
  GLVL_CHECK_ARG(gray || (any.ndim() == 3 && any.shape(2) == 3),
                 what << " must be HxW (gray) or HxWx3 (BGR), got shape " << ShapeString(any));
  GLVL_CHECK_ARG(any.shape(0) > 0 && any.shape(1) > 0,
                 what << " is empty: shape " << ShapeString(any));
  NumpyImage image;
  // No copy when the array is already uint8 and C-contiguous.
  image.array = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
  if (!image.array) throw py::error_already_set();
  // The library never writes to its inputs: a read-only array is fine.
  image.mat = cv::Mat(static_cast<int>(any.shape(0)), static_cast<int>(any.shape(1)),
                      CV_8UC(gray ? 1 : 3), const_cast<std::uint8_t*>(image.array.data()));
  return image;
}

py::array NumpyFromMat(const cv::Mat& input) {
  GLVL_CHECK_ARG(input.dims == 2, "cannot convert a cv::Mat of " << input.dims << " dims to numpy");
  const py::dtype dtype = DtypeOfDepth(input.depth());
  std::vector<py::ssize_t> shape = {input.rows, input.cols};
  if (input.channels() > 1) shape.push_back(input.channels());
  if (input.total() == 0) return py::array(dtype, shape);
  const cv::Mat mat = input.isContinuous() ? input : input.clone();
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(mat.step[0]),
                                      static_cast<py::ssize_t>(mat.elemSize())};
  if (mat.channels() > 1) strides.push_back(static_cast<py::ssize_t>(mat.elemSize1()));
  // The capsule holds a cv::Mat header, so the pixels live as long as the array does.
  auto* holder = new cv::Mat(mat);
  py::capsule base(holder, [](void* pointer) { delete static_cast<cv::Mat*>(pointer); });
  return py::array(dtype, shape, strides, holder->data, base);
}

py::array NumpyFromMatx33(const cv::Matx33d& matrix) {
  py::array_t<double> array({3, 3});
  std::memcpy(array.mutable_data(), matrix.val, sizeof(matrix.val));
  return std::move(array);
}

Config ConfigFromPython(py::handle object, const std::string& source) {
  if (object.is_none()) return Config();
  if (!py::isinstance<py::dict>(object)) {
    throw py::type_error("a config must be a dict, got " +
                         std::string(py::str(py::type::handle_of(object).attr("__name__"))));
  }
  // JSON is YAML: the dict goes through the same parser as a config file. numpy scalars and
  // arrays become plain numbers and lists; paths become strings.
  const py::object fspath = py::module_::import("os").attr("fspath");
  const py::object path_like = py::module_::import("os").attr("PathLike");
  const py::cpp_function plain([fspath, path_like](py::object value) -> py::object {
    if (py::hasattr(value, "tolist")) return value.attr("tolist")();
    if (py::isinstance(value, path_like)) return fspath(value);
    throw py::type_error("config value " + std::string(py::repr(value)) + " of type " +
                         std::string(py::str(py::type::handle_of(value).attr("__name__"))) +
                         " is not a number, string, bool, list or dict");
  });
  const std::string text =
      py::str(py::module_::import("json").attr("dumps")(object, py::arg("default") = plain));
  return Config::Parse(text, source);
}

py::dict DictFromConfig(const Config& config) {
  const YAML::Node root = YAML::Load(config.ToYaml());
  if (!root.IsMap()) return py::dict();
  return py::dict(PythonFromYaml(root));
}

}  // namespace glvl::python
