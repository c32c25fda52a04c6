glvl_add_test(estimators
  SOURCES homography_test.cc homography_refinement_test.cc
  DEPS glvl::estimators opencv_imgproc)
