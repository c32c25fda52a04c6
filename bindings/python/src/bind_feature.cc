// feature layer: detectors and matchers, created by name from the plugin registries.
#include <pybind11/stl.h>

#include <opencv2/imgproc.hpp>

#include "common.h"
#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/util/check.h"

namespace glvl::python {
namespace {

using namespace pybind11::literals;

// A config block from a plugin name or a dict with a `name` key.
Config BlockFromPython(const py::object& config, const char* kind) {
  const std::string source = std::string("<") + kind + ">";
  if (py::isinstance<py::str>(config)) return ConfigFromPython(py::dict("name"_a = config), source);
  return ConfigFromPython(config, source);
}

// A detector and the block it was created from, every default filled in.
struct PyDetector {
  std::unique_ptr<Detector> detector;
  Config config;
};

struct PyMatcher {
  std::unique_ptr<Matcher> matcher;
  Config config;
};

// Descriptors received from Python: `mat` is a header on `array`'s data. float32 rows compare
// with L2, uint8 rows with Hamming.
struct NumpyDescriptors {
  py::array array;
  cv::Mat mat;
  DescriptorNorm norm = DescriptorNorm::kL2;
};

NumpyDescriptors DescriptorsFromNumpy(const py::object& object, const char* what) {
  const py::array any = py::array::ensure(object);
  if (!any) throw py::type_error(std::string(what) + " must be a numpy array");
  GLVL_CHECK_ARG(any.ndim() == 2, what << " must be 2-dimensional (one row per feature), got "
                                       << any.ndim() << " dimensions");
  NumpyDescriptors out;
  const py::dtype dtype = any.dtype();
  if (dtype.kind() == 'u' && dtype.itemsize() == 1) {
    out.array = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
    out.norm = DescriptorNorm::kHamming;
  } else if (dtype.kind() == 'f') {
    out.array = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
    out.norm = DescriptorNorm::kL2;
  } else {
    GLVL_THROW_ARG(what << " must have dtype float32 (L2) or uint8 (Hamming), got "
                        << std::string(py::str(py::handle(dtype))));
  }
  out.mat = cv::Mat(static_cast<int>(any.shape(0)), static_cast<int>(any.shape(1)),
                    DescriptorType(out.norm), const_cast<void*>(out.array.data()));
  return out;
}

Features FeaturesOf(const NumpyDescriptors& descriptors) {
  Features features;
  features.keypoints.resize(descriptors.mat.rows);
  features.descriptors = descriptors.mat;
  features.norm = descriptors.norm;
  return features;
}

// Detector.
void BindDetector(py::module_& m) {
  py::class_<PyDetector>(m, "Detector",
                         "A local-feature detector plugin (glvl.registry.detectors()), created by "
                         "name: Detector.create('sift') or Detector.create({'name': 'orb', "
                         "'max_features': 2000}).")
      .def_static(
          "create",
          [](const py::object& config) {
            PyDetector out;
            out.config = BlockFromPython(config, "detector");
            out.detector = DetectorRegistry().Create(out.config);
            return out;
          },
          "config"_a,
          "ValueError when the name is missing or unknown (the message lists the registered "
          "ones), a key is unknown or a value invalid.")
      .def_property_readonly("name", [](const PyDetector& d) { return d.detector->Name(); })
      .def_property_readonly(
          "norm", [](const PyDetector& d) { return DescriptorNormName(d.detector->Norm()); },
          "'L2' (float32 descriptors) or 'Hamming' (uint8 descriptors).")
      .def_property_readonly(
          "config", [](const PyDetector& d) { return DictFromConfig(d.config); },
          "The detector's config block, every default filled in.")
      .def(
          "detect",
          [](const PyDetector& d, const py::object& image, const py::object& mask) {
            const NumpyImage pixels = ImageFromNumpy(image, "image");
            std::optional<NumpyImage> mask_pixels;
            if (!mask.is_none()) mask_pixels = ImageFromNumpy(mask, "mask");
            Features features;
            {
              py::gil_scoped_release release;
              cv::Mat gray = pixels.mat;
              if (gray.channels() == 3) cv::cvtColor(pixels.mat, gray, cv::COLOR_BGR2GRAY);
              features = d.detector->Detect(gray, mask_pixels ? mask_pixels->mat : cv::Mat());
            }
            py::array_t<float> keypoints(
                {static_cast<py::ssize_t>(features.size()), py::ssize_t{2}});
            float* xy = keypoints.mutable_data();
            for (const cv::KeyPoint& keypoint : features.keypoints) {
              *xy++ = keypoint.pt.x;
              *xy++ = keypoint.pt.y;
            }
            return py::make_tuple(keypoints, NumpyFromMat(features.descriptors));
          },
          "image"_a, "mask"_a = py::none(),
          "Detects keypoints in an HxW gray or HxWx3 BGR uint8 image (BGR is converted to gray). "
          "`mask`: HxW, features are kept where it is nonzero. Returns (keypoints, descriptors): "
          "Nx2 float32 (x, y) in OpenCV's pixel convention, strongest first, and N rows of "
          "float32 (L2) or uint8 (Hamming). The GIL is released while detecting.")
      .def("__repr__",
           [](const PyDetector& d) { return "Detector('" + d.detector->Name() + "')"; });
}

// Matcher.
void BindMatcher(py::module_& m) {
  py::class_<PyMatcher>(m, "Matcher",
                        "A descriptor matcher (glvl.registry.matchers()): nearest neighbours with "
                        "Lowe's ratio test and a mutual check. Matcher.create('bruteforce') or "
                        "Matcher.create({'name': 'flann', 'ratio': 0.8}).")
      .def_static(
          "create",
          [](const py::object& config) {
            PyMatcher out;
            out.config = BlockFromPython(config, "matcher");
            out.matcher = MatcherRegistry().Create(out.config);
            return out;
          },
          "config"_a)
      .def_property_readonly("name", [](const PyMatcher& mt) { return mt.matcher->Name(); })
      .def_property_readonly(
          "config", [](const PyMatcher& mt) { return DictFromConfig(mt.config); },
          "The matcher's config block, every default filled in.")
      .def(
          "match",
          [](const PyMatcher& mt, const py::object& query, const py::object& train) {
            const NumpyDescriptors q = DescriptorsFromNumpy(query, "query");
            const NumpyDescriptors t = DescriptorsFromNumpy(train, "train");
            std::vector<cv::DMatch> matches;
            {
              py::gil_scoped_release release;
              matches = mt.matcher->Match(FeaturesOf(q), FeaturesOf(t));
            }
            const auto n = static_cast<py::ssize_t>(matches.size());
            py::array_t<std::int32_t> indices({n, py::ssize_t{2}});
            py::array_t<float> distances(n);
            std::int32_t* index = indices.mutable_data();
            float* distance = distances.mutable_data();
            for (const cv::DMatch& match : matches) {
              *index++ = match.queryIdx;
              *index++ = match.trainIdx;
              *distance++ = match.distance;
            }
            return py::make_tuple(indices, distances);
          },
          "query"_a, "train"_a,
          "Matches query descriptors to train descriptors (as Detector.detect returns them: "
          "float32 rows compare with L2, uint8 rows with Hamming). Returns (indices, distances): "
          "Mx2 int32 (query row, train row) and M float32, by increasing distance. ValueError when "
          "the two sides differ in type or width. The GIL is released while matching.")
      .def("__repr__", [](const PyMatcher& mt) { return "Matcher('" + mt.matcher->Name() + "')"; });
}

}  // namespace

void BindFeature(py::module_& m) {
  BindDetector(m);
  BindMatcher(m);
}

}  // namespace glvl::python
