glvl_add_library(util
  SOURCES binary_io.cc config.cc csv.cc progress.cc strings.cc
  HEADERS binary_io.h check.h config.h csv.h options.h progress.h registry.h strings.h timer.h
  PUBLIC_DEPS opencv_core
  PRIVATE_DEPS GDAL::GDAL yaml-cpp)  # GDAL for csv.cc's tokenizer alone: not in any header
