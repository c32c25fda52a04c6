glvl_add_test(dnn SOURCES dnn_test.cc lightglue_test.cc postprocess_test.cc
  DEPS glvl::dnn glvl::plugins glvl::testing opencv_imgcodecs opencv_imgproc)
