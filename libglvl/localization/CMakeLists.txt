glvl_add_library(localization
  SOURCES evaluation.cc frame_geometry.cc frame_matching.cc integrity.cc localizer.cc
    localizer_options.cc outputs.cc presets.cc
  HEADERS evaluation.h fix.h integrity.h localizer.h outputs.h presets.h
  PUBLIC_DEPS glvl_retrieval glvl_estimators glvl_camera glvl_feature glvl_georef glvl_util
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_calib3d)
