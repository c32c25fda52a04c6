glvl_add_test(camera SOURCES camera_test.cc frame_meta_test.cc DEPS glvl::camera opencv_imgcodecs)
