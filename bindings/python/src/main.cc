// glvl._core: the one extension module of the glvl Python package. Each layer binds its part;
// the glvl package (glvl/__init__.py) re-exports it.
//
// Errors: the library's std::invalid_argument (bad input, bad config) becomes ValueError and
// std::runtime_error (I/O, GDAL) RuntimeError, by pybind11's standard translation.
#include "common.h"
#include "plugins/builtin_plugins.h"

#ifndef GLVL_VERSION
#define GLVL_VERSION "unknown"
#endif

PYBIND11_MODULE(_core, m) {
  namespace python = glvl::python;
  m.doc() = "glvl: visual localization of drone camera frames on geo-referenced maps (GLVL).";
  m.attr("__version__") = GLVL_VERSION;
  glvl::RegisterBuiltinPlugins();
  python::BindUtil(m);
  python::BindGeoref(m);
  python::BindCamera(m);
  python::BindFeature(m);
  python::BindPlugins(m);
  python::BindSimulation(m);
  python::BindLocalization(m);
}
