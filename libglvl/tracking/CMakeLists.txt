glvl_add_library(tracking
  SOURCES flight.cc frame_odometry.cc track_filter.cc tracker.cc
  HEADERS flight.h frame_odometry.h track_filter.h tracker.h
  PUBLIC_DEPS glvl_localization glvl_feature glvl_estimators glvl_camera glvl_georef glvl_util
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
