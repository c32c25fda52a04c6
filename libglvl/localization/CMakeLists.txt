glvl_add_library(localization
  SOURCES evaluation.cc integrity.cc localizer.cc outputs.cc presets.cc
  HEADERS evaluation.h fix.h integrity.h localizer.h outputs.h presets.h
  PUBLIC_DEPS glvl_retrieval glvl_estimators glvl_camera glvl_feature glvl_georef glvl_util
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_calib3d)
