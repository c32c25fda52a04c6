// util layer: configs as Python dicts.
#include <pybind11/stl/filesystem.h>

#include <cstdint>
#include <filesystem>

#include "common.h"

namespace glvl::python {

void BindUtil(py::module_& m) {
  using namespace pybind11::literals;

  m.def(
      "load_config",
      [](const std::filesystem::path& path) { return DictFromConfig(Config::Load(path.string())); },
      "path"_a,
      "Reads a YAML or JSON config file into a dict (the form Localizer, Detector.create and the "
      "options classes take). RuntimeError when it cannot be read, ValueError when it does not "
      "parse.");
  m.def(
      "config_to_yaml", [](const py::dict& config) { return ConfigFromPython(config).ToYaml(); },
      "config"_a, "The YAML text of a config dict, as glvl writes config.yaml.");

  // For the tests of the numpy conversions (private: not in the stubs).
  m.def(
      "_image_view",
      [](const py::object& image) {
        const NumpyImage view = ImageFromNumpy(image, "image");
        return py::make_tuple(reinterpret_cast<std::uintptr_t>(view.mat.data), view.mat.rows,
                              view.mat.cols, view.mat.channels());
      },
      "image"_a, "(data address, rows, cols, channels) of the cv::Mat an image array becomes.");
  m.def(
      "_image_roundtrip",
      [](const py::object& image) {
        return NumpyFromMat(ImageFromNumpy(image, "image").mat.clone());
      },
      "image"_a, "An image array through cv::Mat and back (a copy, owned by the new array).");
}

}  // namespace glvl::python
