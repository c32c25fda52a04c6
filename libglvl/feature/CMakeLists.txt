glvl_add_library(feature
  SOURCES compact_descriptors.cc detector.cc features.cc matcher.cc
  HEADERS compact_descriptors.h detector.h features.h matcher.h
  PUBLIC_DEPS glvl_util opencv_core opencv_features2d opencv_flann
  PRIVATE_DEPS Eigen3::Eigen)
