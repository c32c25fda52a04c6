glvl_add_library(testing NOT_IN_UMBRELLA
  SOURCES detector_conformance.cc synthetic_map.cc
  HEADERS detector_conformance.h synthetic_map.h
  PUBLIC_DEPS glvl_feature glvl_georef opencv_core opencv_imgproc
  PRIVATE_DEPS GDAL::GDAL opencv_imgcodecs)
