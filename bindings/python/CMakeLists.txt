# The glvl Python package: one pybind11 extension, glvl._core, with one Bind<Layer>() function per
# layer (as pycolmap), wrapped by the pure-Python package in glvl/.
#
# In the build tree the package is assembled in ${CMAKE_CURRENT_BINARY_DIR}/glvl (the extension and
# copies of glvl/*.py, *.pyi, py.typed), so tests import it with PYTHONPATH set to this folder.
# `pip install .` (scikit-build-core, see pyproject.toml) builds this target from the same tree
# and installs only the `python` component: the extension, beside the package files in the wheel.
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)

# NO_EXTRAS: no LTO (the layers it links are not LTO objects, and a serial LTO link only takes
# longer) and no strip here (scikit-build-core strips the installed module).
pybind11_add_module(_core MODULE NO_EXTRAS
  src/main.cc
  src/conversions.cc
  src/bind_util.cc
  src/bind_georef.cc
  src/bind_camera.cc
  src/bind_feature.cc
  src/bind_plugins.cc
  src/bind_simulation.cc
  src/bind_localization.cc)
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The layers the module binds, linked statically (they are built position independent).
target_link_libraries(_core PRIVATE
  glvl_tracking glvl_localization glvl_simulation glvl_plugins glvl_retrieval glvl_estimators glvl_camera
  glvl_feature glvl_georef glvl_util yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(_core PRIVATE GLVL_VERSION="${PROJECT_VERSION}")
set_target_properties(_core PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/glvl"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# The package's Python files, copied beside the extension (configure_file re-copies on change).
set(GLVL_PYTHON_FILES __init__.py registry.py _core.pyi py.typed)
foreach(file ${GLVL_PYTHON_FILES})
  configure_file(glvl/${file} "${CMAKE_CURRENT_BINARY_DIR}/glvl/${file}" COPYONLY)
endforeach()

if(SKBUILD)
  # pip install .: the package files come from wheel.packages; only the extension is installed.
  install(TARGETS _core LIBRARY DESTINATION glvl COMPONENT python)
else()
  # cmake --install: the whole package under a site-packages folder of the prefix.
  set(GLVL_PYTHON_INSTALL_DIR
      "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
      CACHE STRING "Where cmake --install puts the glvl Python package, relative to the prefix")
  install(TARGETS _core LIBRARY DESTINATION "${GLVL_PYTHON_INSTALL_DIR}/glvl" COMPONENT python)
  list(TRANSFORM GLVL_PYTHON_FILES PREPEND glvl/)
  install(FILES ${GLVL_PYTHON_FILES} DESTINATION "${GLVL_PYTHON_INSTALL_DIR}/glvl" COMPONENT python)
endif()
