glvl_add_library(testing
  SOURCES detector_conformance.cc
  HEADERS detector_conformance.h
  PUBLIC_DEPS glvl_feature opencv_core opencv_imgproc)
