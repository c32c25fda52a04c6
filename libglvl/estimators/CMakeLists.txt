glvl_add_library(estimators
  SOURCES homography.cc homography_refinement.cc
  HEADERS homography.h homography_refinement.h
  PUBLIC_DEPS glvl_util opencv_core opencv_calib3d Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
