glvl_add_test(localization SOURCES localizer_test.cc evaluation_test.cc
  integrity_test.cc
  options_test.cc
  presets_test.cc
  DEPS glvl::localization glvl::testing glvl::plugins opencv_imgproc opencv_imgcodecs)
