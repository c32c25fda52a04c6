glvl_add_test(tracking SOURCES flight_test.cc frame_odometry_test.cc track_filter_test.cc
  tracker_test.cc
  DEPS glvl::tracking glvl::testing glvl::plugins opencv_imgproc opencv_imgcodecs)
