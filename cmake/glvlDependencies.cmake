# Finds glvl's dependencies. Included by the build and by the installed glvlConfig.cmake, so that a
# project calling find_package(glvl) gets the same imported targets.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc features2d calib3d flann dnn)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2 REQUIRED)
find_package(GDAL REQUIRED CONFIG)  # its version file accepts only exact minor versions
find_package(yaml-cpp 0.6 REQUIRED)
find_package(LAPACK REQUIRED)  # DescriptorReduction's eigensolver (Debian: via libceres-dev's ATLAS)

# GeographicLib ships a find module, not a package config, under /usr/share/cmake/geographiclib.
if(NOT TARGET glvl_GeographicLib)
  list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib /usr/local/share/cmake/geographiclib)
  find_package(GeographicLib REQUIRED)
  add_library(glvl_GeographicLib INTERFACE IMPORTED)
  set_target_properties(glvl_GeographicLib PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${GeographicLib_LIBRARIES}")
endif()
